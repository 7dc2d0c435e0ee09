import { test } from 'node:test';
import assert from 'node:assert/strict';
import { clipTimeAt, targetFrameOf, trajectoryOffset, trajectoryPath, movePathPoint, setKey } from '../js/core/trajectory.js';

const paste = { position: [1, 2, 3], start_frame: 10, time_scale: 0.5, trajectory: { 0: [0, 0, 0], 4: [0.4, 0, 0] } };

test('clip time and target frame are inverse', () => {
	assert.equal(clipTimeAt(paste, 14), 2);
	assert.equal(targetFrameOf(paste, 2), 14);
	assert.equal(clipTimeAt(paste, 10), 0);
});

test('offsets interpolate linearly between keyed frames and hold beyond them', () => {
	assert.deepEqual(trajectoryOffset(paste.trajectory, 2), [0.2, 0, 0]);
	assert.deepEqual(trajectoryOffset(paste.trajectory, 9), [0.4, 0, 0]);
	assert.deepEqual(trajectoryOffset({}, 3), [0, 0, 0]);
	assert.deepEqual(trajectoryOffset({ 10: [1, 1, 1], 2: [0, 0, 0] }, 6), [0.5, 0.5, 0.5], 'keys are sorted numerically');
});

test('the path has one point per clip frame at position + offset', () => {
	const path = trajectoryPath(paste, 5);
	assert.equal(path.length, 5);
	assert.deepEqual(path[4].point, [1.4, 2, 3]);
	assert.equal(path[4].t, 18);
});

test('dragging a path point keys that frame and pins the ends', () => {
	const p = { position: [0, 0, 0], start_frame: 0, time_scale: 1, trajectory: {} };
	const next = movePathPoint(p, 10, 5, [0, 1, 0]);
	assert.deepEqual(next, { 0: [0, 0, 0], 9: [0, 0, 0], 5: [0, 1, 0] });
	assert.deepEqual(p.trajectory, {}, 'the input is not changed');
	assert.deepEqual(trajectoryOffset(next, 7), [0, 0.5, 0]);
});

test('keys are set in time order and replace a key at the same time', () => {
	let c = setKey(undefined, 5, [1, 0, 0]);
	c = setKey(c, 0, [0, 0, 0]);
	c = setKey(c, 5, [2, 0, 0]);
	assert.deepEqual(c, { interpolation: 'linear', keys: [[0, [0, 0, 0]], [5, [2, 0, 0]]] });
});

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { clipTimeAt, targetFrameOf, trajectoryOffset, trajectoryPath, movePathPoint, setKey, removeKey, hasKey, channelValue, keyMarks, pathPointUnder, keyedValue, isKeyed, shownClipTime } from '../../web_client/js/core/trajectory.js';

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

test('the clip time shown at a frame is held at the clip\'s ends', () => {
	assert.equal(shownClipTime(paste, 14, 5), 2);
	assert.equal(shownClipTime(paste, 4, 5), 0, 'before the start');
	assert.equal(shownClipTime(paste, 30, 5), 4, 'after the last clip frame');
	assert.equal(shownClipTime(paste, 30), 10, 'clip length unknown: only the start is held');
});

test('a keyed channel\'s value comes from its curve, an unkeyed one\'s from the constant', () => {
	const p = { position: [9, 9, 9], rotation: [1, 0, 0, 0], scale: 2, keys: { position: { interpolation: 'linear', keys: [[0, [0, 0, 0]], [4, [4, 0, -4]]] }, scale: { keys: [] } } };
	assert.ok(isKeyed(p, 'position'));
	assert.ok(!isKeyed(p, 'scale'), 'an empty curve is no key');
	assert.ok(!isKeyed(p, 'rotation'));
	assert.deepEqual(keyedValue(p, 'position', 1), [1, 0, -1]);
	assert.deepEqual(keyedValue(p, 'position', 7), [4, 0, -4], 'held after the last key, not the constant');
	assert.deepEqual(keyedValue(p, 'scale', 1), [2, 2, 2]);
	assert.deepEqual(keyedValue(p, 'rotation', 1), [1, 0, 0, 0]);
	assert.equal(keyedValue(p, 'weight', 1), 1, 'no weight keys: full weight');
});

test('with position keys, the path follows them and a dragged point keys its offset from them', () => {
	const p = { position: [9, 9, 9], start_frame: 0, time_scale: 1, trajectory: { 0: [0, 0, 1] },
		keys: { position: { interpolation: 'linear', keys: [[0, [0, 0, 0]], [4, [4, 0, 0]]] } } };
	assert.deepEqual(trajectoryPath(p, 5).map((q) => q.point), [[0, 0, 1], [1, 0, 1], [2, 0, 1], [3, 0, 1], [4, 0, 1]]);
	const next = movePathPoint(p, 5, 2, [2, 1, 1]);
	assert.deepEqual(next['2'], [0, 1, 1], 'the point minus the keyed position at clip frame 2');
	assert.deepEqual(trajectoryPath({ ...p, trajectory: next }, 5)[2].point, [2, 1, 1], 'drawn where it was dropped');
});

test('keys are set in time order and replace a key at the same time', () => {
	let c = setKey(undefined, 5, [1, 0, 0]);
	c = setKey(c, 0, [0, 0, 0]);
	c = setKey(c, 5, [2, 0, 0]);
	assert.deepEqual(c, { interpolation: 'linear', keys: [[0, [0, 0, 0]], [5, [2, 0, 0]]] });
});

test('a key takes the interpolation asked for, else keeps the curve\'s', () => {
	let c = setKey(undefined, 0, 1, 'smooth');
	assert.equal(c.interpolation, 'smooth');
	c = setKey(c, 4, 0.5);
	assert.deepEqual(c, { interpolation: 'smooth', keys: [[0, 1], [4, 0.5]] });
	assert.equal(setKey(c, 2, 0, 'linear').interpolation, 'linear');
});

test('a key stored in single precision is the same key as the time it was set at', () => {
	const t = 2 / 3;
	const stored = Math.fround(t);
	assert.notEqual(stored, t);
	const c = { interpolation: 'linear', keys: [[stored, [1, 0, 0]], [5, [0, 0, 0]]] };
	assert.ok(hasKey(c, t));
	assert.deepEqual(setKey(c, t, [2, 0, 0]).keys, [[t, [2, 0, 0]], [5, [0, 0, 0]]], 'replaced, not doubled');
	assert.ok(!hasKey(c, 0.7));
});

test('removing keys: the others stay; the last one leaves an empty linear curve', () => {
	const c = { interpolation: 'smooth', keys: [[0, 1], [3, 0]] };
	assert.deepEqual(removeKey(c, 3), { interpolation: 'smooth', keys: [[0, 1]] });
	assert.deepEqual(c.keys.length, 2, 'the input is not changed');
	assert.deepEqual(removeKey(removeKey(c, 3), 0), { interpolation: 'linear', keys: [] });
	assert.deepEqual(removeKey(c, 1), c, 'no key there: nothing removed');
});

test('a key records the paste\'s current value of its parameter', () => {
	const p = { position: [1, 2, 3], rotation: [0.5, 0.5, 0.5, 0.5], scale: 2 };
	assert.deepEqual(channelValue(p, 'position'), [1, 2, 3]);
	assert.deepEqual(channelValue(p, 'rotation'), [0.5, 0.5, 0.5, 0.5]);
	assert.deepEqual(channelValue(p, 'scale'), [2, 2, 2], 'a uniform scale is widened to three axes');
	assert.deepEqual(channelValue({ ...p, scale: [1, 2, 3] }, 'scale'), [1, 2, 3]);
	assert.equal(channelValue(p, 'weight', 0.25), 0.25);
	assert.throws(() => channelValue(p, 'colour'), /no keyframe channel 'colour'/);
});

test('key marks sit at the target frames of their clip times', () => {
	const p = { start_frame: 10, time_scale: 0.5, keys: { weight: { keys: [[0, 1], [3, 0]] }, position: { keys: [[2, [0, 0, 0]]] } } };
	assert.deepEqual(keyMarks(p), [
		{ channel: 'position', t: 2, frame: 14 },
		{ channel: 'weight', t: 0, frame: 10 },
		{ channel: 'weight', t: 3, frame: 16 },
	]);
	assert.deepEqual(keyMarks({ start_frame: 0, time_scale: 1 }), []);
});

test('the path point under the pointer is the nearest one within the radius', () => {
	const screen = [{ x: 0, y: 0 }, { x: 10, y: 0 }, { x: 20, y: 0 }];
	assert.equal(pathPointUnder(screen, 12, 3, 8), 1);
	assert.equal(pathPointUnder(screen, 16, 0, 8), 2, 'nearer to 2 than to 1');
	assert.equal(pathPointUnder(screen, 10, 9, 8), -1, 'nothing within 8 px');
	assert.equal(pathPointUnder([], 0, 0, 8), -1);
	const stacked = [{ x: 5, y: 5 }, { x: 5, y: 5 }, { x: 5, y: 5.5 }, { x: 5, y: 5 }, { x: 40, y: 0 }];
	assert.equal(pathPointUnder(stacked, 5, 5, 8, 2), 2, 'points on one spot: the one at the playhead');
	assert.equal(pathPointUnder(stacked, 5, 5, 8, 9), 3, 'or the nearest to it');
	assert.equal(pathPointUnder(stacked, 5, 5, 8), 0);
});

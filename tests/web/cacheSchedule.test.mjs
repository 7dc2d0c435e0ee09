import { test } from 'node:test';
import assert from 'node:assert/strict';
import { planCache, framesAhead, frameDetail, heldFrames } from '../../web_client/js/core/cacheSchedule.js';

const base = { frames: 30, loop: true, ahead: 6, behind: 2, maxInFlight: 3, cached: [], inFlight: [] };

test('framesAhead starts at the playhead and wraps only when looping', () => {
	assert.deepEqual(framesAhead(27, 30, 5, true), [27, 28, 29, 0, 1]);
	assert.deepEqual(framesAhead(27, 30, 5, false), [27, 28, 29]);
	assert.deepEqual(framesAhead(0, 3, 10, true), [0, 1, 2], 'never more than the frame count');
});

test('an empty cache fetches the nearest frames first, bounded by the requests in flight', () => {
	assert.deepEqual(planCache({ ...base, playhead: 10 }).fetch, [10, 11, 12]);
	assert.deepEqual(planCache({ ...base, playhead: 10, inFlight: [10, 11] }).fetch, [12], 'one slot left');
	assert.deepEqual(planCache({ ...base, playhead: 10, inFlight: [10, 11, 12] }).fetch, [], 'no slot left');
});

test('cached and in-flight frames are not fetched again', () => {
	assert.deepEqual(planCache({ ...base, playhead: 10, cached: [10, 12], inFlight: [11] }).fetch, [13, 14]);
});

test('frames behind the kept window are dropped, the ones just behind kept', () => {
	const plan = planCache({ ...base, playhead: 10, cached: [5, 7, 8, 9, 10, 11, 20] });
	assert.deepEqual(plan.drop, [5, 7, 20]);
});

test('looping keeps the frames after the end that wrap to the start', () => {
	const plan = planCache({ ...base, playhead: 28, cached: [0, 1, 2, 3, 26, 27, 28] });
	// Window ahead: 28, 29, 0, 1, 2, 3; behind: 27, 26.
	assert.deepEqual(plan.drop, []);
	assert.deepEqual(plan.fetch, [29]);
	const noLoop = planCache({ ...base, loop: false, playhead: 28, cached: [0, 1, 26, 27, 28] });
	assert.deepEqual(noLoop.drop, [0, 1]);
});

test('the window ahead holds every frame that fits the budget, at least the minimum', async () => {
	const { aheadForBudget, frameBytes } = await import('../../web_client/js/core/cacheSchedule.js');
	const info = Array.from({ length: 48 }, () => ({ vertices: 50000, faces: 100000 }));
	assert.equal(frameBytes(info[0]), 50000 * 48 + 100000 * 12);
	assert.equal(aheadForBudget(info, 512 * 2 ** 20), 48, '48 frames of 3.6 MB fit in 512 MiB');
	assert.equal(aheadForBudget(info, 36 * 2 ** 20), 10);
	assert.equal(aheadForBudget(info, 1), 4, 'never below the minimum');
	assert.equal(aheadForBudget([], 1), 4);
});

test('frames come as proxies only while the playhead moves and only when larger than the budget', () => {
	assert.equal(frameDetail({ moving: true, faces: 2_000_000, lodTriangles: 100_000 }), 100_000);
	assert.equal(frameDetail({ moving: false, faces: 2_000_000, lodTriangles: 100_000 }), 0, 'at rest: whole');
	assert.equal(frameDetail({ moving: true, faces: 24_000, lodTriangles: 100_000 }), 0, 'small frames: whole');
	assert.equal(frameDetail({ moving: true, faces: 2_000_000, lodTriangles: 0 }), 0, 'proxies turned off');
});

test('a proxy at the resting playhead is not held, so the plan fetches it whole; elsewhere it stays', () => {
	const entries = new Map([[3, { lod: 0 }], [4, { lod: 100_000 }], [5, { lod: 100_000 }], [6, { lod: 0 }]]);
	assert.deepEqual(heldFrames(entries, new Set(), 4, true), [3, 4, 5, 6], 'moving: proxies are fine');
	assert.deepEqual(heldFrames(entries, new Set(), 4, false), [3, 5, 6], 'at rest on 4: fetch 4 whole');
	assert.deepEqual(heldFrames(entries, new Set([6]), 4, false), [3, 5], 'stale frames are refetched too');
	const plan = planCache({ ...base, playhead: 4, cached: heldFrames(entries, new Set(), 4, false) });
	assert.equal(plan.fetch[0], 4, 'the playhead first');
});

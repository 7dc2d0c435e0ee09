import { test } from 'node:test';
import assert from 'node:assert/strict';
import { wrapFrame, stepFrame, advanceClock, frameAtX, xOfFrame, layoutBars, pasteRange, layoutPasteBars } from '../../web_client/js/core/timeline.js';

test('stepping wraps when looping and stops at the ends otherwise', () => {
	assert.equal(stepFrame(29, 1, 30, true), 0);
	assert.equal(stepFrame(0, -1, 30, true), 29);
	assert.equal(stepFrame(29, 1, 30, false), 29);
	assert.equal(stepFrame(0, -1, 30, false), 0);
	assert.equal(wrapFrame(65, 30, true), 5);
});

test('the clock advances one frame per period and carries the rest', () => {
	// 24 fps: a period of 41.67 ms.
	let { steps, carryMs } = advanceClock(30, 0, 24);
	assert.equal(steps, 0);
	({ steps, carryMs } = advanceClock(30, carryMs, 24));
	assert.equal(steps, 1);
	assert.ok(Math.abs(carryMs - (60 - 1000 / 24)) < 1e-9);
	assert.equal(advanceClock(1000, 0, 24).steps, 24);
});

test('scrubbing maps the track ends to the first and last frame', () => {
	assert.equal(frameAtX(0, 300, 30), 0);
	assert.equal(frameAtX(300, 300, 30), 29);
	assert.equal(frameAtX(-50, 300, 30), 0);
	assert.equal(frameAtX(150, 300, 31), 15);
	assert.equal(xOfFrame(15, 300, 30), 150);
});

test('overlapping features get different rows, disjoint ones share', () => {
	const bars = layoutBars([
		{ id: 1, start: 0, end: 10 },
		{ id: 2, start: 5, end: 8 },
		{ id: 3, start: 11, end: 20 },
		{ id: 4, start: 9, end: 12 },
	]);
	assert.deepEqual(bars.map((b) => b.row), [0, 1, 0, 1]);
	assert.equal(bars.rows, 2);
	for (const a of bars) for (const b of bars) if (a !== b && a.row === b.row) assert.ok(a.end < b.start || b.end < a.start);
});

test('a paste covers its clip stretched by the time scale', () => {
	assert.deepEqual(pasteRange({ start_frame: 3, time_scale: 1 }, 12), { start: 3, end: 14 });
	assert.deepEqual(pasteRange({ start_frame: 3, time_scale: 0.5 }, 12), { start: 3, end: 25 });
});

test('pastes become bars over their target frames, overlapping ones in separate rows, fades clamped', () => {
	const pastes = [
		{ id: 'p1', start_frame: 5, time_scale: 1, fade_in: 2, fade_out: 3 },
		{ id: 'p2', start_frame: 8, time_scale: 0.5, fade_in: 0, fade_out: 0 },
		{ id: 'p3', start_frame: 20, time_scale: 2, fade_in: 40, fade_out: 9 },
	];
	const frames = { p1: 10, p2: 4, p3: 5 };
	const bars = layoutPasteBars(pastes, (p) => frames[p.id]);
	// p1: clip frames 0..9 at 5..14; p2: 0..3 at half speed, 8..14; p3: 0..4 at double speed, 20..22.
	assert.deepEqual(bars.map((b) => [b.id, b.start, b.end, b.row]), [['p1', 5, 14, 0], ['p2', 8, 14, 1], ['p3', 20, 22, 0]]);
	assert.equal(bars.rows, 2);
	assert.deepEqual([bars[0].fadeIn, bars[0].fadeOut], [2, 3]);
	assert.deepEqual([bars[2].fadeIn, bars[2].fadeOut], [3, 0], 'a fade longer than the bar covers it, no more');
	const unknown = layoutPasteBars([{ id: 'p9', start_frame: 3, time_scale: 1 }], () => undefined);
	assert.deepEqual([unknown[0].start, unknown[0].end, unknown[0].fadeIn], [3, 3, 0], 'an unreadable clip is drawn one frame long');
	assert.equal(layoutPasteBars([], () => 1).rows, 0);
});

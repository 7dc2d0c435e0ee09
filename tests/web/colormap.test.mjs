import { test } from 'node:test';
import assert from 'node:assert/strict';
import { divergingColor, vertexColors, curvatureLegend, curvatureSpan, deltaE, cielab, HALF_LENGTHS, STOP_POSITIONS, REGION_COLOR, SELECTED_COLOR, SURFACE_COLOR } from '../../web_client/js/core/colormap.js';

test('the map is white at zero, blue for concave, red for convex, clamped', () => {
	const [r0, g0, b0] = divergingColor(0);
	assert.ok(r0 > 0.9 && g0 > 0.9 && b0 > 0.9);
	const [rc, , bc] = divergingColor(-1);
	assert.ok(bc > rc);
	const [rv, , bv] = divergingColor(1);
	assert.ok(rv > bv);
	assert.deepEqual(divergingColor(5), divergingColor(1));
	assert.deepEqual(divergingColor(NaN), divergingColor(0));
});

test('the overlays win over the map: selected over region over curvature', () => {
	const a = { curvature: [0, 50, 50, -50], region: [0, 1, 1, 0], feature: [-1, 0, 2, -1] };
	const out = new Float32Array(12);
	vertexColors(4, a, { mode: 'curvature', gamma: 25, showRegion: true, selected: new Set([2]) }, out);
	assert.deepEqual([...out.slice(3, 6)], REGION_COLOR.map(Math.fround));
	assert.deepEqual([...out.slice(6, 9)], SELECTED_COLOR.map(Math.fround));
	vertexColors(4, a, { mode: 'plain', gamma: 25, showRegion: false, selected: new Set() }, out);
	assert.deepEqual([...out.slice(3, 6)], SURFACE_COLOR.map(Math.fround), 'plain mode, no region');
});

test('the legend puts gamma on the convex half and spans twice gamma', () => {
	assert.equal(curvatureSpan(25), 50);
	const { gradient, ticks } = curvatureLegend(25);
	assert.match(gradient, /^linear-gradient\(to right, rgb/);
	const g = ticks.find((t) => t.label.startsWith('γ'));
	assert.equal(g.position, 0.75);
	assert.deepEqual(ticks.map((t) => t.position), [0, 0.5, 0.75, 1]);
});

test('with the server range the map spans its percentiles: low is full blue, high full red, 0 white', () => {
	const range = { signed: [-10, 40], magnitude: [0.5, 42] };
	const a = { curvature: [-10, 0, 40, 20, -5, 400] };
	const out = new Float32Array(18);
	vertexColors(6, a, { mode: 'curvature', gamma: 25, range, showRegion: false }, out);
	const at = (i) => [...out.slice(3 * i, 3 * i + 3)];
	assert.deepEqual(at(0), divergingColor(-1).map(Math.fround));
	assert.deepEqual(at(1), divergingColor(0).map(Math.fround));
	assert.deepEqual(at(2), divergingColor(1).map(Math.fround));
	assert.deepEqual(at(3), divergingColor(0.5).map(Math.fround), 'each half scaled on its own');
	assert.deepEqual(at(4), divergingColor(-0.5).map(Math.fround));
	assert.deepEqual(at(5), at(2), 'clamped above the high percentile');
	// |curv|: 0 white, the magnitude's high percentile full red, the sign ignored.
	vertexColors(6, a, { mode: 'magnitude', gamma: 25, range, showRegion: false }, out);
	assert.deepEqual(at(1), divergingColor(0).map(Math.fround));
	assert.deepEqual(at(0), divergingColor(10 / 42).map(Math.fround));
	assert.deepEqual(at(4), divergingColor(5 / 42).map(Math.fround));
	assert.deepEqual(at(5), divergingColor(1).map(Math.fround));
});

test('the legend shows the server range at its ends, 0 and gamma where they fall', () => {
	const range = { signed: [-10, 40], magnitude: [0.5, 42] };
	const { ticks } = curvatureLegend(25, range, 'curvature');
	assert.deepEqual(ticks.map((t) => t.label), ['-10', '0', 'γ=25', '40']);
	assert.deepEqual(ticks.map((t) => t.position), [0, 0.5, 0.5 + 0.5 * (25 / 40), 1]);
	const outside = curvatureLegend(60, range, 'curvature');
	assert.deepEqual(outside.ticks.map((t) => t.label), ['-10', '0', '40'], 'gamma beyond the range has no tick');
	const magnitude = curvatureLegend(25, range, 'magnitude');
	assert.deepEqual(magnitude.ticks.map((t) => t.label), ['0', 'γ=25', '42']);
	assert.equal(magnitude.ticks[1].position, 25 / 42);
	assert.match(magnitude.gradient, /^linear-gradient\(to right, rgb\(237,237,237\) 0%/, 'white at |curv| = 0');
	// A range without both signs (or none at all) falls back to +-2|gamma|.
	assert.deepEqual(curvatureLegend(25, { signed: [1, 40], magnitude: [1, 40] }).ticks, curvatureLegend(25).ticks);
});

test('CIELAB of known colours: white, black and the sRGB primaries', () => {
	const near = (a, b) => a.forEach((v, i) => assert.ok(Math.abs(v - b[i]) < 0.2, `${a} against ${b}`));
	near(cielab([1, 1, 1]), [100, 0, 0]);
	near(cielab([0, 0, 0]), [0, 0, 0]);
	// Published values for sRGB red and blue (D65).
	near(cielab([1, 0, 0]), [53.24, 80.09, 67.2]);
	near(cielab([0, 0, 1]), [32.3, 79.19, -107.86]);
});

test('each half of the map runs at an even pace in CIELAB, from white to its end', () => {
	for (const [sign, length] of [[-1, HALF_LENGTHS.concave], [1, HALF_LENGTHS.convex]]) {
		const steps = 127;
		const expected = length / steps;
		for (let i = 0; i < steps; ++i) {
			// The path's length over the step (a chord alone is shorter where it turns, at a stop;
			// the map's table still cuts that corner by 2%).
			let d = 0;
			for (let j = 0; j < 8; ++j) d += deltaE(divergingColor((sign * (i + j / 8)) / steps), divergingColor((sign * (i + (j + 1) / 8)) / steps));
			assert.ok(Math.abs(d - expected) <= 0.03 * expected, `step ${i} of the ${sign < 0 ? 'concave' : 'convex'} half: ${d} against ${expected}`);
		}
	}
	// The ends and the middle are the stops' colours.
	assert.deepEqual(divergingColor(0).map((v) => +v.toFixed(6)), [0.93, 0.93, 0.93]);
	assert.deepEqual(divergingColor(-1).map((v) => +v.toFixed(6)), [0.13, 0.28, 0.72]);
	assert.deepEqual(divergingColor(1).map((v) => +v.toFixed(6)), [0.7, 0.05, 0.12]);
	// 127 levels over 2 to 4 units of the map (server/api/curvature_scale.h) keep a level step
	// under CIE76's just-noticeable 2.3 with 2.8 units, what splash-flip-64's range gives.
	assert.ok(Math.max(HALF_LENGTHS.concave, HALF_LENGTHS.convex) * 2.8 / 127 < 2.3, JSON.stringify(HALF_LENGTHS));
	// The inner stops move off +-0.5 to where the pace puts them, the legend with them.
	assert.deepEqual(STOP_POSITIONS.map(([x]) => x), [-1, -0.5, 0, 0.5, 1]);
	for (const [x, u] of STOP_POSITIONS) {
		assert.ok(Math.sign(u) === Math.sign(x) || x === 0);
		assert.deepEqual(divergingColor(u).map((v) => +v.toFixed(3)), divergingColor(x === 0 ? 0 : u).map((v) => +v.toFixed(3)));
	}
});

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { divergingColor, vertexColors, curvatureLegend, curvatureSpan, REGION_COLOR, SELECTED_COLOR, SURFACE_COLOR } from '../js/core/colormap.js';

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

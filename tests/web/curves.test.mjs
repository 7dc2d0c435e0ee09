import { test } from 'node:test';
import assert from 'node:assert/strict';
import { curveAt, rotationAt, slerp } from '../../web_client/js/core/curves.js';

const near = (actual, expected, what, eps = 1e-12) => {
	const a = Array.isArray(actual) ? actual : [actual];
	const e = Array.isArray(expected) ? expected : [expected];
	assert.equal(a.length, e.length, what);
	a.forEach((v, i) => assert.ok(Math.abs(v - e[i]) <= eps, `${what}: ${JSON.stringify(actual)} vs ${JSON.stringify(expected)}`));
};

const deg = Math.PI / 180;
/** The unit quaternion [w, x, y, z] of a turn by `angle` radians about z. */
const aboutZ = (angle) => [Math.cos(angle / 2), 0, 0, Math.sin(angle / 2)];

test('a curve passes through its keys, linear or smooth', () => {
	const keys = [[0, [0, 0, 0]], [1, [1, 2, 3]], [3, [-1, 0, 5]], [4, [2, 2, 2]]];
	for (const interpolation of ['linear', 'smooth']) {
		for (const [t, v] of keys) near(curveAt({ interpolation, keys }, t), v, `${interpolation} at key ${t}`);
	}
});

test('linear: the midpoint between two keys is their mean; numbers and vectors alike', () => {
	near(curveAt({ interpolation: 'linear', keys: [[0, [0, 0, 0]], [2, [2, 4, -2]]] }, 1), [1, 2, -1], 'vector');
	near(curveAt({ keys: [[0, 0], [4, 1]] }, 1), 0.25, 'a weight a quarter of the way (linear by default)');
	assert.equal(typeof curveAt({ keys: [[0, 0], [4, 1]] }, 1), 'number', 'a number curve gives a number');
});

test('both ends hold: the first value before the first key, the last after the last', () => {
	for (const interpolation of ['linear', 'smooth']) {
		const curve = { interpolation, keys: [[2, [1, 1, 1]], [5, [4, 0, 2]], [6, [0, 0, 0]]] };
		near(curveAt(curve, -3), [1, 1, 1], `${interpolation} before`);
		near(curveAt(curve, 10), [0, 0, 0], `${interpolation} after`);
	}
	near(curveAt({ keys: [[3, 0.5]] }, 0), 0.5, 'a single key holds everywhere');
	near(curveAt({ keys: [[3, 0.5]] }, 9), 0.5, 'a single key holds everywhere');
});

test('smooth: cubic Hermite with Catmull-Rom tangents, one-sided at the ends (hand-computed)', () => {
	// Keys (0, 0), (1, 1), (3, 0). Tangents: first one-sided (1 - 0) / 1 = 1; middle
	// (0 - 0) / (3 - 0) = 0; last one-sided (0 - 1) / (3 - 1) = -0.5. At s = 0.5 the Hermite basis
	// is h00 = h01 = 0.5, h10 = h/8, h11 = -h/8, so:
	//   t = 0.5 (h = 1): 0 * 0.5 + 1 * 1/8 + 1 * 0.5 + 0 * (-1/8) = 0.625
	//   t = 2   (h = 2): 1 * 0.5 + 0 * 2/8 + 0 * 0.5 + (-0.5) * (-2/8) = 0.625
	const curve = { interpolation: 'smooth', keys: [[0, 0], [1, 1], [3, 0]] };
	near(curveAt(curve, 0.5), 0.625, 'first segment');
	near(curveAt(curve, 2), 0.625, 'second segment');
	near(curveAt({ interpolation: 'linear', keys: curve.keys }, 0.5), 0.5, 'linear differs there');
});

test('smooth: an interior segment of uniformly spaced keys on t^2 is exact (central differences are exact derivatives)', () => {
	const keys = [0, 1, 2, 3].map((t) => [t, [t * t, 2 * t, -t * t]]);
	near(curveAt({ interpolation: 'smooth', keys }, 1.5), [2.25, 3, -2.25], 'at 1.5', 1e-12);
	near(curveAt({ interpolation: 'smooth', keys }, 1.25), [1.5625, 2.5, -1.5625], 'at 1.25', 1e-12);
});

test('smooth between two keys is a straight line (both one-sided tangents are the chord)', () => {
	const keys = [[1, [0, 0, 0]], [5, [4, -8, 2]]];
	near(curveAt({ interpolation: 'smooth', keys }, 2), [1, -2, 0.5], 'a quarter along');
});

test('rotation: slerp of a 90° turn at its middle is the 45° turn, on the shortest arc', () => {
	const keys = [[0, [1, 0, 0, 0]], [2, aboutZ(90 * deg)]];
	near(rotationAt({ interpolation: 'linear', keys }, 1), aboutZ(45 * deg), '45°', 1e-12);
	near(rotationAt({ interpolation: 'linear', keys }, 0.5), aboutZ(22.5 * deg), 'a quarter: 22.5° (constant angular speed)', 1e-12);
	const flipped = [[0, [1, 0, 0, 0]], [2, aboutZ(90 * deg).map((c) => -c)]];
	near(rotationAt({ interpolation: 'linear', keys: flipped }, 1), aboutZ(45 * deg), 'the negated key is the same turn: still 45°, not the long way', 1e-12);
});

test('rotation: smooth eases the slerp parameter with a smoothstep 3s² - 2s³', () => {
	const keys = [[0, [1, 0, 0, 0]], [4, aboutZ(90 * deg)]];
	// s = 1/4 eases to 3/16 - 2/64 = 0.15625 of 90°; the middle stays the middle.
	near(rotationAt({ interpolation: 'smooth', keys }, 1), aboutZ(0.15625 * 90 * deg), 'a quarter along', 1e-12);
	near(rotationAt({ interpolation: 'smooth', keys }, 2), aboutZ(45 * deg), 'half way', 1e-12);
	near(rotationAt({ interpolation: 'smooth', keys }, -1), [1, 0, 0, 0], 'held before', 1e-12);
	near(rotationAt({ interpolation: 'smooth', keys }, 9), aboutZ(90 * deg), 'held after', 1e-12);
});

test('rotation keys are normalised; nearly equal ones blend without dividing by a vanishing sine', () => {
	near(rotationAt({ keys: [[0, [2, 0, 0, 0]]] }, 5), [1, 0, 0, 0], 'a single non-unit key');
	near(rotationAt({ keys: [[0, [0, 0, 0, 3]], [1, [0, 0, 0, 1]]] }, 0.5), [0, 0, 0, 1], 'scaled copies of one turn');
	const a = aboutZ(0);
	const b = aboutZ(0.001);
	const mid = slerp(a, b, 0.5);
	assert.ok(mid.every(Number.isFinite));
	near(mid, aboutZ(0.0005), 'the nlerp of close turns is their mid turn to within 1e-9', 1e-9);
});

// Keyframe curves evaluated as the server does (core/src/edit/curves.cpp), so that what the
// editor draws at the playhead (gizmo, path) is where the server renders the paste. A curve is
// {interpolation: 'linear'|'smooth', keys: [[t, value], ...]} with t increasing; a value is a
// number (weight), [x, y, z] (position, scale) or a quaternion [w, x, y, z] (rotation). Both ends
// hold: before the first key the first value, after the last key the last. Pure: no DOM.

/** The segment [i, i + 1] holding `time` and the parameter s in it, clamped at the ends. */
function locate(keys, time) {
	if (keys.length === 1 || time <= keys[0][0]) return { i: 0, s: 0 };
	const last = keys.length - 1;
	if (time >= keys[last][0]) return { i: last - 1, s: 1 };
	let i = 0;
	while (keys[i + 1][0] <= time) ++i;
	return { i, s: (time - keys[i][0]) / (keys[i + 1][0] - keys[i][0]) };
}

// Numbers and vectors alike, as arrays of components.
const components = (v) => (Array.isArray(v) ? v : [v]);
const shaped = (like, c) => (Array.isArray(like) ? c : c[0]);

/** Catmull-Rom tangent at key i for non-uniform times; one-sided at the first and last key. */
function tangent(keys, i) {
	const a = Math.max(0, i - 1);
	const b = Math.min(i + 1, keys.length - 1);
	const va = components(keys[a][1]);
	const vb = components(keys[b][1]);
	const dt = keys[b][0] - keys[a][0];
	return va.map((x, j) => (vb[j] - x) / dt);
}

/**
 * The value of a number or Vec3 curve at clip time `time`: linear between neighbouring keys, or
 * for 'smooth' a cubic Hermite with Catmull-Rom tangents.
 * @pre curve.keys is non-empty and sorted by time
 */
export function curveAt(curve, time) {
	const keys = curve.keys;
	if (keys.length === 1) return shaped(keys[0][1], components(keys[0][1]).slice());
	const { i, s } = locate(keys, time);
	const p0 = components(keys[i][1]);
	const p1 = components(keys[i + 1][1]);
	if ((curve.interpolation ?? 'linear') === 'linear') return shaped(keys[i][1], p0.map((x, j) => x * (1 - s) + p1[j] * s));
	const h = keys[i + 1][0] - keys[i][0];
	const m0 = tangent(keys, i);
	const m1 = tangent(keys, i + 1);
	const s2 = s * s;
	const s3 = s2 * s;
	const h00 = 2 * s3 - 3 * s2 + 1;
	const h10 = h * (s3 - 2 * s2 + s);
	const h01 = -2 * s3 + 3 * s2;
	const h11 = h * (s3 - s2);
	return shaped(keys[i][1], p0.map((x, j) => x * h00 + m0[j] * h10 + p1[j] * h01 + m1[j] * h11));
}

/** The quaternion [w, x, y, z] scaled to unit length. */
function normalizedQuat(q) {
	const n = Math.hypot(q[0], q[1], q[2], q[3]);
	return q.map((c) => c / n);
}

/** Spherical linear interpolation on the shortest arc; nearly equal quaternions blend linearly. */
export function slerp(a, b, s) {
	let c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
	if (c < 0) {
		b = b.map((x) => -x);
		c = -c;
	}
	let wa = 1 - s;
	let wb = s;
	if (c < 0.9995) {
		const angle = Math.acos(c);
		const sine = Math.sin(angle);
		wa = Math.sin((1 - s) * angle) / sine;
		wb = Math.sin(s * angle) / sine;
	}
	return normalizedQuat(a.map((x, j) => wa * x + wb * b[j]));
}

/**
 * The rotation curve's unit quaternion [w, x, y, z] at clip time `time`: slerp between
 * neighbouring keys, for 'smooth' with the parameter eased by a smoothstep.
 * @pre curve.keys is non-empty, sorted by time, no quaternion all zero
 */
export function rotationAt(curve, time) {
	const keys = curve.keys;
	if (keys.length === 1) return normalizedQuat(keys[0][1]);
	let { i, s } = locate(keys, time);
	if (curve.interpolation === 'smooth') s = s * s * (3 - 2 * s);
	return slerp(normalizedQuat(keys[i][1]), normalizedQuat(keys[i + 1][1]), s);
}

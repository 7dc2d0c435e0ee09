// Paste placement over time: clip time of a target frame, the trajectory offsets (interpolated
// linearly between keyed clip frames, as the server does) and keyframe curves. Pure: no DOM.

/** Clip time shown at target frame t: (t - start_frame) * time_scale (may be outside the clip). */
export function clipTimeAt(paste, t) {
	return (t - paste.start_frame) * paste.time_scale;
}

/** Target frame showing clip time k. */
export function targetFrameOf(paste, k) {
	return paste.start_frame + k / paste.time_scale;
}

/** The sorted numeric keys of a trajectory object {"k": [dx,dy,dz]}. */
export function trajectoryKeys(trajectory) {
	return Object.keys(trajectory ?? {})
		.map(Number)
		.filter(Number.isFinite)
		.sort((a, b) => a - b);
}

/** Offset at clip time k: linear between keyed frames, constant beyond the ends, 0 with no keys. */
export function trajectoryOffset(trajectory, k) {
	const keys = trajectoryKeys(trajectory);
	if (keys.length === 0) return [0, 0, 0];
	const at = (key) => trajectory[String(key)];
	if (k <= keys[0]) return at(keys[0]).slice();
	if (k >= keys[keys.length - 1]) return at(keys[keys.length - 1]).slice();
	const j = keys.findIndex((key) => key >= k);
	const k0 = keys[j - 1];
	const k1 = keys[j];
	const a = (k - k0) / (k1 - k0);
	return [0, 1, 2].map((i) => at(k0)[i] + a * (at(k1)[i] - at(k0)[i]));
}

/**
 * The paste's path: one point per clip frame 0..clipFrames-1, position + trajectory offset.
 * @returns {{k:number, t:number, point:number[]}[]}
 */
export function trajectoryPath(paste, clipFrames) {
	const out = [];
	for (let k = 0; k < clipFrames; ++k) {
		const o = trajectoryOffset(paste.trajectory, k);
		out.push({ k, t: targetFrameOf(paste, k), point: [0, 1, 2].map((i) => paste.position[i] + o[i]) });
	}
	return out;
}

/**
 * A new trajectory in which clip frame k's point is `point` (a dragged path point); the others
 * keep their current offsets (the path's ends are pinned so the drag stays local).
 * @returns {object} a fresh trajectory object; the input is not changed.
 */
export function movePathPoint(paste, clipFrames, k, point) {
	const next = { ...(paste.trajectory ?? {}) };
	const pin = (key) => {
		if (!(String(key) in next)) next[String(key)] = trajectoryOffset(paste.trajectory, key);
	};
	pin(0);
	pin(clipFrames - 1);
	next[String(k)] = [0, 1, 2].map((i) => point[i] - paste.position[i]);
	return next;
}

/**
 * A keyframe curve with value set at clip time t (replacing a key at the same time).
 * @returns {{interpolation:string, keys:Array}} a fresh curve, keys sorted by time.
 */
export function setKey(curve, t, value) {
	const keys = (curve?.keys ?? []).filter(([kt]) => kt !== t);
	keys.push([t, value]);
	keys.sort((a, b) => a[0] - b[0]);
	return { interpolation: curve?.interpolation ?? 'linear', keys };
}

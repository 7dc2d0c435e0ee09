// Paste placement over time: clip time of a target frame, the trajectory offsets (interpolated
// linearly between keyed clip frames, as the server does), the path point under the pointer, and
// keyframe curves and the paste's keyed values. Pure: no DOM.

import { curveAt, rotationAt } from './curves.js';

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
 * The clip time the server shows at target frame t: clipTimeAt clamped to the clip's frames
 * 0..clipFrames-1 (the paste is not drawn outside them; at the ends it is held). With
 * clipFrames unknown (a clip the user cannot read) only the start is clamped.
 */
export function shownClipTime(paste, t, clipFrames = Infinity) {
	return Math.min(Math.max(0, clipFrames - 1), Math.max(0, clipTimeAt(paste, t)));
}

/**
 * The paste's path: one point per clip frame 0..clipFrames-1, keyed position + trajectory offset.
 * @returns {{k:number, t:number, point:number[]}[]}
 */
export function trajectoryPath(paste, clipFrames) {
	const out = [];
	for (let k = 0; k < clipFrames; ++k) {
		const o = trajectoryOffset(paste.trajectory, k);
		const position = keyedValue(paste, 'position', k);
		out.push({ k, t: targetFrameOf(paste, k), point: [0, 1, 2].map((i) => position[i] + o[i]) });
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
	const position = keyedValue(paste, 'position', k);
	next[String(k)] = [0, 1, 2].map((i) => point[i] - position[i]);
	return next;
}

/** The paste parameters that can be keyframed, in the order the server lists them. */
export const KEY_CHANNELS = ['position', 'rotation', 'scale', 'weight'];

/** Key times are stored in single precision: times closer than this name the same key. */
const SAME_TIME = 1e-4;

/**
 * The value a key of `channel` records for the paste as it stands: its position, rotation
 * (quaternion [w, x, y, z]), scale (per axis, a uniform number widened) or, for weight, `weight`.
 */
export function channelValue(paste, channel, weight = 1) {
	switch (channel) {
		case 'position': return paste.position.slice();
		case 'rotation': return paste.rotation.slice();
		case 'scale': return Array.isArray(paste.scale) ? paste.scale.slice() : [paste.scale, paste.scale, paste.scale];
		case 'weight': return weight;
		default: throw new Error(`no keyframe channel '${channel}' (one of ${KEY_CHANNELS.join(', ')})`);
	}
}

/** Whether the paste's channel has keys (which then replace its constant on the server). */
export function isKeyed(paste, channel) {
	return (paste.keys?.[channel]?.keys.length ?? 0) > 0;
}

/**
 * The value of `channel` at clip time t as the server evaluates it: the curve where the channel
 * has keys, else the paste's constant (channelValue; weight 1, the fades aside).
 */
export function keyedValue(paste, channel, t) {
	if (!isKeyed(paste, channel)) return channelValue(paste, channel);
	const curve = paste.keys[channel];
	return channel === 'rotation' ? rotationAt(curve, t) : curveAt(curve, t);
}

/**
 * A keyframe curve with value set at clip time t (replacing a key at the same time).
 * @param {string} [interpolation] 'linear' or 'smooth'; default the curve's own, else linear
 * @returns {{interpolation:string, keys:Array}} a fresh curve, keys sorted by time.
 */
export function setKey(curve, t, value, interpolation) {
	const keys = (curve?.keys ?? []).filter(([kt]) => Math.abs(kt - t) > SAME_TIME);
	keys.push([t, value]);
	keys.sort((a, b) => a[0] - b[0]);
	return { interpolation: interpolation ?? curve?.interpolation ?? 'linear', keys };
}

/** The curve without its key at clip time t (a fresh curve; an empty one clears the channel on the server). */
export function removeKey(curve, t) {
	const keys = (curve?.keys ?? []).filter(([kt]) => Math.abs(kt - t) > SAME_TIME);
	// With no keys left the server drops only a linear curve from what it lists.
	return { interpolation: keys.length > 0 ? curve.interpolation ?? 'linear' : 'linear', keys };
}

/** Whether the curve has a key at clip time t. */
export function hasKey(curve, t) {
	return (curve?.keys ?? []).some(([kt]) => Math.abs(kt - t) <= SAME_TIME);
}

/**
 * Every key of the paste as a mark at its target frame, channel by channel.
 * @returns {{channel:string, t:number, frame:number}[]}
 */
export function keyMarks(paste) {
	const out = [];
	for (const channel of KEY_CHANNELS) {
		for (const [t] of paste.keys?.[channel]?.keys ?? []) out.push({ channel, t, frame: targetFrameOf(paste, t) });
	}
	return out;
}

/**
 * The path point nearest a pointer, among points already in window pixels. Points that lie on
 * top of each other (an unmoved stretch of the path) go to the one nearest `preferred`, the clip
 * frame at the playhead, which is the one the user sees the paste at.
 * @param {{x:number,y:number}[]} screenPoints the path's points on screen, index = clip frame
 * @returns {number} its index, or -1 when none lies within `radius` pixels.
 */
export function pathPointUnder(screenPoints, x, y, radius, preferred = 0) {
	const SAME_SPOT = 1; // pixels
	let best = -1;
	let bestDistance = Infinity;
	screenPoints.forEach((p, i) => {
		const d = Math.hypot(p.x - x, p.y - y);
		if (d > radius) return;
		const tie = Math.abs(d - bestDistance) <= SAME_SPOT;
		if ((!tie && d < bestDistance) || (tie && Math.abs(i - preferred) < Math.abs(best - preferred))) {
			best = i;
			bestDistance = tie ? Math.min(d, bestDistance) : d;
		}
	});
	return best;
}

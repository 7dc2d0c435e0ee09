// Timeline maths: playback clock to frame, stepping, scrubbing, and feature bars. Pure: no DOM.

/** Clamps or wraps frame t into [0, frames). */
export function wrapFrame(t, frames, loop) {
	if (frames <= 0) return 0;
	if (loop) return ((Math.round(t) % frames) + frames) % frames;
	return Math.min(frames - 1, Math.max(0, Math.round(t)));
}

/** The frame after `delta` steps from t (arrows: delta = +-1). */
export function stepFrame(t, delta, frames, loop) {
	return wrapFrame(t + delta, frames, loop);
}

/**
 * How many frames the clock advances after `elapsedMs` at `fps`, carrying the remainder.
 * @returns {{steps:number, carryMs:number}}
 */
export function advanceClock(elapsedMs, carryMs, fps) {
	const period = 1000 / fps;
	const total = elapsedMs + carryMs;
	const steps = Math.floor(total / period);
	return { steps, carryMs: total - steps * period };
}

/** Frame under x pixels on a track `width` wide showing frames 0..frames-1 (a scrub). */
export function frameAtX(x, width, frames) {
	if (frames <= 1 || width <= 0) return 0;
	const u = Math.min(1, Math.max(0, x / width));
	return Math.round(u * (frames - 1));
}

/** Left edge in pixels of frame t's cell (cells are width / frames wide). */
export function xOfFrame(t, width, frames) {
	return frames <= 0 ? 0 : (t / frames) * width;
}

/**
 * Lays features out as bars: rows so that overlapping ranges never share one.
 * @param {{id:number,start:number,end:number}[]} features
 * @returns {{id:number,start:number,end:number,row:number}[]} in the input order; `rows` the count.
 */
export function layoutBars(features) {
	const rowEnds = [];
	const order = [...features].map((f, i) => ({ f, i })).sort((a, b) => a.f.start - b.f.start || a.f.end - b.f.end);
	const bars = new Array(features.length);
	for (const { f, i } of order) {
		let row = rowEnds.findIndex((end) => end < f.start);
		if (row < 0) {
			row = rowEnds.length;
			rowEnds.push(f.end);
		} else {
			rowEnds[row] = f.end;
		}
		bars[i] = { id: f.id, start: f.start, end: f.end, row };
	}
	bars.rows = rowEnds.length;
	return bars;
}

/** Target frames a paste covers: start_frame + k / time_scale for clip frames k in [0, clipFrames). */
export function pasteRange(paste, clipFrames) {
	const first = Math.round(paste.start_frame);
	const last = Math.round(paste.start_frame + (clipFrames - 1) / paste.time_scale);
	return { start: first, end: Math.max(first, last) };
}

/**
 * Pastes laid out as bars like the features: each one's target frame span (pasteRange) and its
 * fades in frames, in rows so that overlapping spans never share one.
 * @param {object[]} pastes as the server lists them
 * @param {(paste:object) => number|undefined} clipFramesOf frames of the paste's clip (undefined: unknown, 1 frame drawn)
 * @returns {{id:string,start:number,end:number,row:number,fadeIn:number,fadeOut:number}[]} in the input order; `rows` the count.
 */
export function layoutPasteBars(pastes, clipFramesOf) {
	const spans = pastes.map((p) => ({ id: p.id, ...pasteRange(p, clipFramesOf(p) ?? 1) }));
	const bars = layoutBars(spans).map((b, i) => {
		const length = b.end - b.start + 1;
		// Clamped to the span so that the drawn ramps stay inside the bar.
		const fadeIn = Math.min(length, Math.max(0, pastes[i].fade_in ?? 0));
		const fadeOut = Math.min(length - fadeIn, Math.max(0, pastes[i].fade_out ?? 0));
		return { ...b, fadeIn, fadeOut };
	});
	bars.rows = Math.max(...bars.map((b) => b.row + 1), 0);
	return bars;
}

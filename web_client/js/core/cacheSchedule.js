// Which frames to fetch and which to drop around the playhead: the cache-ahead policy of the
// frame cache, kept free of DOM and WebGL so node's test runner covers it.

/**
 * Frames in playback order from the playhead: t, t+1, ... (wrapping when looping), `count` of them.
 * @pre 0 <= t < frames
 */
export function framesAhead(t, frames, count, loop) {
	const out = [];
	for (let k = 0; k < count && k < frames; ++k) {
		let f = t + k;
		if (f >= frames) {
			if (!loop) break;
			f %= frames;
		}
		out.push(f);
	}
	return out;
}

/**
 * Plans one step of the cache.
 * @param {object} s
 * @param {number} s.playhead current frame
 * @param {number} s.frames frame count
 * @param {boolean} s.loop whether playback wraps
 * @param {number} s.ahead frames to keep ready from the playhead on (the playhead included)
 * @param {number} s.behind frames behind the playhead kept (for stepping back) before dropping
 * @param {number} s.maxInFlight bound on concurrent requests
 * @param {Iterable<number>} s.cached frames decoded and held
 * @param {Iterable<number>} s.inFlight frames being fetched
 * @returns {{fetch:number[], drop:number[]}} `fetch` in priority order (nearest first), never more
 *   than maxInFlight - |inFlight|; `drop` the cached frames outside the window, to dispose.
 */
export function planCache(s) {
	const cached = new Set(s.cached);
	const inFlight = new Set(s.inFlight);
	const wanted = framesAhead(s.playhead, s.frames, Math.max(1, s.ahead), s.loop);
	const keep = new Set(wanted);
	for (let k = 1; k <= s.behind; ++k) {
		let f = s.playhead - k;
		if (f < 0) {
			if (!s.loop) break;
			f += s.frames;
		}
		keep.add(f);
	}
	const budget = Math.max(0, s.maxInFlight - inFlight.size);
	const fetch = wanted.filter((f) => !cached.has(f) && !inFlight.has(f)).slice(0, budget);
	const drop = [...cached].filter((f) => !keep.has(f)).sort((a, b) => a - b);
	return { fetch, drop };
}

/** Bytes one decoded frame holds: position, normal, colour and three attributes per vertex, an index per face. */
export function frameBytes(info) {
	return info.vertices * (3 + 3 + 3 + 3) * 4 + info.faces * 3 * 4;
}

/**
 * How many frames ahead the cache may hold within a memory budget: all of them when they fit
 * (playback after the first pass then never refetches), else as many as the largest frames allow.
 * @param {{vertices:number, faces:number}[]} frameInfo per frame (GET .../animations/{id})
 * @returns {number} in [minimum, frameInfo.length] (at least 1)
 */
export function aheadForBudget(frameInfo, budgetBytes, minimum = 4) {
	const n = frameInfo.length;
	if (n === 0) return Math.max(1, minimum);
	const largest = Math.max(1, ...frameInfo.map(frameBytes));
	return Math.min(n, Math.max(minimum, Math.floor(budgetBytes / largest)));
}

/**
 * The level of detail to ask for frame t (GET .../frames/{t}?lod=N): a proxy of at most
 * `lodTriangles` triangles while the playhead moves (playing or scrubbing) and the frame has more,
 * else the full frame (0).
 * @param {{moving:boolean, faces:number, lodTriangles:number}} s
 * @returns {number} the triangle budget, or 0 for full resolution
 */
export function frameDetail({ moving, faces, lodTriangles }) {
	return moving && lodTriangles > 0 && faces > lodTriangles ? lodTriangles : 0;
}

/**
 * The frames the plan may treat as held: every fresh entry, except a proxy at the playhead once
 * the playhead rests, which is fetched again whole.
 * @param {Map<number, {lod:number}>} entries held frames
 * @param {Set<number>} stale frames a newer revision changed
 * @returns {number[]}
 */
export function heldFrames(entries, stale, playhead, moving) {
	const out = [];
	for (const [t, e] of entries) if (!stale.has(t) && !(e.lod > 0 && !moving && t === playhead)) out.push(t);
	return out;
}

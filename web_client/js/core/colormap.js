// Colours of the curvature map and of the detection overlays, and the legend that explains them.
// Pure: no DOM, no WebGL; colours are [r, g, b] in 0..1 (linear).

/**
 * Diverging blue - white - red stops over [-1, 1]: concave blue, flat white, convex red. The map
 * runs through them at an even pace in CIELAB (see `divergingColor`), so the stops at +-0.5 sit
 * where that pace puts them (`STOP_POSITIONS`).
 */
const STOPS = [
	[-1.0, [0.13, 0.28, 0.72]],
	[-0.5, [0.42, 0.62, 0.9]],
	[0.0, [0.93, 0.93, 0.93]],
	[0.5, [0.95, 0.55, 0.38]],
	[1.0, [0.7, 0.05, 0.12]],
];

export const REGION_COLOR = [1.0, 0.55, 0.0];
export const SELECTED_COLOR = [0.95, 0.15, 0.95];
export const SURFACE_COLOR = [0.55, 0.72, 0.9];

/** The colour at x in [-1, 1] on the polyline through the stops, linear in x between them. */
function polylineColor(x) {
	for (let i = 1; i < STOPS.length; ++i) {
		const [x1, c1] = STOPS[i];
		const [x0, c0] = STOPS[i - 1];
		if (x <= x1) {
			const a = (x - x0) / (x1 - x0);
			return [0, 1, 2].map((k) => c0[k] + a * (c1[k] - c0[k]));
		}
	}
	return STOPS[STOPS.length - 1][1].slice();
}

/** CIELAB (D65) of a linear-sRGB colour. */
export function cielab([r, g, b]) {
	const f = (t) => (t > 216 / 24389 ? Math.cbrt(t) : (24389 / 27 * t + 16) / 116);
	const x = f((0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047);
	const y = f(0.2126 * r + 0.7152 * g + 0.0722 * b);
	const z = f((0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883);
	return [116 * y - 16, 500 * (x - y), 200 * (y - z)];
}

/** The CIE76 colour difference, Euclidean in CIELAB. */
export function deltaE(c1, c2) {
	const [a, b] = [cielab(c1), cielab(c2)];
	return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

// Each half of the map, white to its end, re-timed so that equal steps of u are equal steps of
// CIELAB distance along the stops' polyline: a curvature level step (the server spaces Draco's
// curvature levels evenly in u, server/api/curvature_scale.h) is then the same visible change
// wherever it falls. The table holds the map at TABLE_STEPS + 1 even u per half.
const TABLE_STEPS = 1024;
const ARC_SAMPLES = 4096;

function evenPaceHalf(sign) {
	const xs = [];
	const arc = [0];
	for (let i = 0; i <= ARC_SAMPLES; ++i) {
		xs.push((sign * i) / ARC_SAMPLES);
		if (i > 0) arc.push(arc[i - 1] + deltaE(polylineColor(xs[i - 1]), polylineColor(xs[i])));
	}
	const length = arc[ARC_SAMPLES];
	const table = [];
	let j = 1;
	for (let i = 0; i <= TABLE_STEPS; ++i) {
		const target = (length * i) / TABLE_STEPS;
		while (j < ARC_SAMPLES && arc[j] < target) ++j;
		const a = arc[j] > arc[j - 1] ? Math.min(1, Math.max(0, (target - arc[j - 1]) / (arc[j] - arc[j - 1]))) : 0;
		table.push(polylineColor(xs[j - 1] + a * (xs[j] - xs[j - 1])));
	}
	// Where each stop of this half lies in the re-timed u.
	const stops = STOPS.filter(([x]) => x * sign >= 0).map(([x]) => [x, (sign * arc[Math.round(Math.abs(x) * ARC_SAMPLES)]) / length]);
	return { table, length, stops };
}

const HALVES = { concave: evenPaceHalf(-1), convex: evenPaceHalf(1) };

/** The CIELAB length of each half of the map (white to full blue, white to full red). */
export const HALF_LENGTHS = { concave: HALVES.concave.length, convex: HALVES.convex.length };

/** [stop x, its position in u] for each stop, in order: where the legend's gradient puts them. */
export const STOP_POSITIONS = [...HALVES.concave.stops, ...HALVES.convex.stops.filter(([x]) => x > 0)];

/** The colour of u in [-1, 1] (clamped; NaN white) on the diverging map. */
export function divergingColor(u) {
	const x = Math.min(1, Math.max(-1, Number.isFinite(u) ? u : 0));
	const { table } = x < 0 ? HALVES.concave : HALVES.convex;
	const at = Math.abs(x) * TABLE_STEPS;
	const i = Math.min(TABLE_STEPS - 1, Math.floor(at));
	const a = at - i;
	return [0, 1, 2].map((k) => table[i][k] + a * (table[i + 1][k] - table[i][k]));
}

/**
 * The span of the map without a server range: curvature +-span maps to the ends, so gamma sits
 * at the middle of the red half.
 */
export function curvatureSpan(gamma) {
	return Math.max(1e-6, 2 * Math.abs(gamma || 1));
}

/**
 * How display values map onto the colours. With the server's robust range (`GET .../detection`
 * `color_range`: 2nd and 98th percentiles over the whole sequence, the same in every frame) the
 * signed map sends its low end to full blue, 0 to white and its high end to full red (each half
 * scaled on its own, so an asymmetric range keeps white at flat); the magnitude map sends 0 to
 * white and the high percentile of |curvature| to full red. Without a range, +-curvatureSpan(gamma).
 * @param {'curvature'|'magnitude'} mode
 * @param {{signed:number[], magnitude:number[]}|null|undefined} range
 * @returns {{low:number, high:number, toUnit:(v:number)=>number}} toUnit gives the map's [-1, 1]
 */
export function colorScale(mode, gamma, range) {
	const fallback = curvatureSpan(gamma);
	if (mode === 'magnitude') {
		const top = range && range.magnitude[1] > 0 ? range.magnitude[1] : fallback;
		return { low: 0, high: top, toUnit: (v) => Math.abs(v) / top };
	}
	const usable = range && range.signed[0] < 0 && range.signed[1] > 0;
	const low = usable ? range.signed[0] : -fallback;
	const high = usable ? range.signed[1] : fallback;
	return { low, high, toUnit: (v) => (v >= 0 ? v / high : v / -low) };
}

/**
 * Fills `out` (3 floats per vertex) with each vertex's display colour.
 * @param {object} a per-vertex arrays (any may be missing): curvature, region, feature
 * @param {object} d display: {mode: 'curvature'|'magnitude'|'plain', gamma, range (the server's
 *   color_range, optional), showRegion, selected: Set of feature indices (the values of the
 *   `feature` attribute)}
 */
export function vertexColors(count, a, d, out) {
	const mapped = (d.mode === 'curvature' || d.mode === 'magnitude') && a.curvature;
	const scale = mapped ? colorScale(d.mode, d.gamma, d.range) : null;
	const selected = d.selected ?? new Set();
	for (let i = 0; i < count; ++i) {
		let c = SURFACE_COLOR;
		if (scale) c = divergingColor(scale.toUnit(a.curvature[i]));
		if (d.showRegion && a.region && a.region[i] > 0.5) c = REGION_COLOR;
		if (a.feature && selected.size > 0 && selected.has(Math.round(a.feature[i]))) c = SELECTED_COLOR;
		out[3 * i] = c[0];
		out[3 * i + 1] = c[1];
		out[3 * i + 2] = c[2];
	}
	return out;
}

/**
 * The legend of the map: CSS gradient stops and labelled ticks at the range's ends, 0 and gamma
 * (gamma only where it falls inside the range).
 * @returns {{gradient:string, ticks:{position:number,label:string}[]}} position in 0..1 left to right.
 */
export function curvatureLegend(gamma, range = null, mode = 'curvature') {
	const scale = colorScale(mode, gamma, range);
	const css = (c) => `rgb(${c.map((v) => Math.round(v * 255)).join(',')})`;
	const magnitude = mode === 'magnitude';
	// The magnitude map uses the white-to-red half of the stops, stretched over the whole bar.
	const colours = new Map(STOPS);
	const placed = STOP_POSITIONS.map(([x, u]) => [u, colours.get(x)]);
	const stops = magnitude ? placed.filter(([u]) => u >= 0).map(([u, c]) => [2 * u - 1, c]) : placed;
	const gradient = `linear-gradient(to right, ${stops.map(([x, c]) => `${css(c)} ${((x + 1) / 2) * 100}%`).join(', ')})`;
	const position = (v) => (magnitude ? scale.toUnit(v) : (scale.toUnit(v) + 1) / 2);
	const ticks = [scale.low, ...(magnitude ? [] : [0]), scale.high].map((v) => ({ position: position(v), label: fmt(v) }));
	const g = magnitude ? Math.abs(gamma) : gamma;
	if (g > scale.low && g < scale.high) ticks.push({ position: position(g), label: `γ=${fmt(g)}` });
	return { gradient, ticks: ticks.sort((x, y) => x.position - y.position) };
}

function fmt(v) {
	return Math.abs(v) >= 100 ? v.toFixed(0) : Number(v.toPrecision(3)).toString();
}

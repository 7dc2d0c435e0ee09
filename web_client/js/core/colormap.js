// Colours of the curvature map and of the detection overlays, and the legend that explains them.
// Pure: no DOM, no WebGL; colours are [r, g, b] in 0..1 (linear).

/** Diverging blue - white - red stops over [-1, 1]: concave blue, flat white, convex red. */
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

/** The colour of u in [-1, 1] (clamped) on the diverging map. */
export function divergingColor(u) {
	const x = Math.min(1, Math.max(-1, Number.isFinite(u) ? u : 0));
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

/**
 * The span of the map for threshold gamma: curvature +-span maps to the ends, so gamma sits at
 * the middle of the red half and the threshold is visible as a colour.
 */
export function curvatureSpan(gamma) {
	return Math.max(1e-6, 2 * Math.abs(gamma || 1));
}

/**
 * Fills `out` (3 floats per vertex) with each vertex's display colour.
 * @param {object} a per-vertex arrays (any may be missing): curvature, region, feature
 * @param {object} d display: {mode: 'curvature'|'plain', gamma, showRegion, selected: Set of feature
 *   indices (the values of the `feature` attribute)}
 */
export function vertexColors(count, a, d, out) {
	const span = curvatureSpan(d.gamma);
	const selected = d.selected ?? new Set();
	for (let i = 0; i < count; ++i) {
		let c = SURFACE_COLOR;
		if (d.mode === 'curvature' && a.curvature) c = divergingColor(a.curvature[i] / span);
		if (d.showRegion && a.region && a.region[i] > 0.5) c = REGION_COLOR;
		if (a.feature && selected.size > 0 && selected.has(Math.round(a.feature[i]))) c = SELECTED_COLOR;
		out[3 * i] = c[0];
		out[3 * i + 1] = c[1];
		out[3 * i + 2] = c[2];
	}
	return out;
}

/**
 * The legend of the curvature map: CSS gradient stops and labelled ticks.
 * @returns {{gradient:string, ticks:{position:number,label:string}[]}} position in 0..1 left to right.
 */
export function curvatureLegend(gamma) {
	const span = curvatureSpan(gamma);
	const css = (c) => `rgb(${c.map((v) => Math.round(v * 255)).join(',')})`;
	const gradient = `linear-gradient(to right, ${STOPS.map(([x, c]) => `${css(c)} ${((x + 1) / 2) * 100}%`).join(', ')})`;
	const ticks = [-span, 0, gamma, span].map((v) => ({ position: (v / span + 1) / 2, label: v === gamma ? `γ=${fmt(v)}` : fmt(v) }));
	return { gradient, ticks };
}

function fmt(v) {
	return Math.abs(v) >= 100 ? v.toFixed(0) : Number(v.toPrecision(3)).toString();
}

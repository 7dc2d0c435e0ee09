// The `X-Attributes` header of a Draco frame: which generic attributes follow the position, in
// order, and how each is encoded (proto/openapi.yaml, getFrame). Pure: no DOM.

/**
 * Parses `curvature:1:levels7/0=-71.1/36=-14.3/81=0/127=71.1,region:1:uint8,feature:1:int16`:
 * integer encodings carry values exactly, float32qN quantised, `levelsB/L=V/...` levels 0..2^B-1
 * of a piecewise-linear scale (its knots, see levelValues); the decoder converts every one to
 * float32.
 * @returns {{name:string, components:number, encoding:string, uniqueId:number,
 *   scale?:{levels:number[], values:number[]}}[]} entry k has Draco unique id k + 1 (the position
 *   is 0).
 * @throws {Error} naming the entry when one is malformed.
 */
export function parseAttributesHeader(header) {
	if (header == null || header.trim() === '') return [];
	return header.split(',').map((entry, k) => {
		const parts = entry.trim().split(':');
		const components = Number(parts[1]);
		if (parts.length !== 3 || parts[0] === '' || !Number.isInteger(components) || components < 1 || !/^(float32(q\d+)?|uint8|int16|int32|levels\d+(\/[^/]+)+)$/.test(parts[2]))
			throw new Error(`X-Attributes entry '${entry}' is not name:components:encoding (float32[qN], uint8, int16, int32, levelsB/L=V/...)`);
		const parsed = { name: parts[0], components, encoding: parts[2], uniqueId: k + 1 };
		if (parts[2].startsWith('levels')) parsed.scale = parseScale(entry, parts[2], components);
		return parsed;
	});
}

function parseScale(entry, encoding, components) {
	const [head, ...knots] = encoding.split('/');
	const bits = Number(head.slice('levels'.length));
	const pairs = knots.map((knot) => knot.split('=').map(Number));
	const levels = pairs.map((p) => p[0]);
	const values = pairs.map((p) => p[1]);
	const increasing = (a) => a.every((x, i) => Number.isFinite(x) && (i === 0 || x > a[i - 1]));
	const ok = components === 1 && bits >= 1 && bits <= 15 && pairs.every((p) => p.length === 2) && pairs.length >= 2 &&
		increasing(levels) && increasing(values) && levels[0] === 0 && levels[levels.length - 1] === 2 ** bits - 1;
	if (!ok) throw new Error(`X-Attributes entry '${entry}': the scale's knots must run from level 0 to 2^B-1, levels and values increasing`);
	return { levels, values };
}

/**
 * Replaces the levels in `array` by their values on `scale` (parseAttributesHeader), in place:
 * piecewise-linear between the knots, clamped to the ends.
 */
export function levelValues(array, scale) {
	const { levels, values } = scale;
	for (let i = 0; i < array.length; ++i) {
		const level = array[i];
		let k = 1;
		while (k < levels.length - 1 && level > levels[k]) ++k;
		const a = Math.min(1, Math.max(0, (level - levels[k - 1]) / (levels[k] - levels[k - 1])));
		array[i] = values[k - 1] + a * (values[k] - values[k - 1]);
	}
	return array;
}

/**
 * The attribute ids and types DRACOLoader.decodeDracoFile needs for these entries: Float32Array
 * for all, Draco's decoder converts integer attributes to it.
 */
export function dracoAttributeMaps(entries) {
	const ids = { position: 0 };
	const types = { position: 'Float32Array' };
	for (const e of entries) {
		ids[e.name] = e.uniqueId;
		types[e.name] = 'Float32Array';
	}
	return { ids, types };
}

/** Every per-vertex attribute the editor draws, in the order it asks for them. */
export const FRAME_ATTRIBUTES = ['curvature', 'region', 'feature'];

/**
 * The attributes to ask for with a frame: none before a detection; then curvature only while a
 * curvature colour map shows it (it is most of the attributes' payload), region only while the
 * region is shown, feature always (the selection's highlight).
 * @param {{mode:'curvature'|'magnitude'|'plain', showRegion:boolean}} display
 * @returns {string[]} in FRAME_ATTRIBUTES order
 */
export function frameAttributes(display, detected) {
	if (!detected) return [];
	const shown = { curvature: display.mode === 'curvature' || display.mode === 'magnitude', region: display.showRegion, feature: true };
	return FRAME_ATTRIBUTES.filter((name) => shown[name]);
}

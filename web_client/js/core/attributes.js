// The `X-Attributes` header of a Draco frame: which generic attributes follow the position, in
// order, and how each is encoded (proto/openapi.yaml, getFrame). Pure: no DOM.

/**
 * Parses `curvature:1:float32q8,region:1:uint8,feature:1:int16`: integer encodings carry values
 * exactly, float32qN quantised; the decoder converts every one to float32.
 * @returns {{name:string, components:number, encoding:string, uniqueId:number}[]} entry k has
 *   Draco unique id k + 1 (the position is 0).
 * @throws {Error} naming the entry when one is malformed.
 */
export function parseAttributesHeader(header) {
	if (header == null || header.trim() === '') return [];
	return header.split(',').map((entry, k) => {
		const parts = entry.trim().split(':');
		const components = Number(parts[1]);
		if (parts.length !== 3 || parts[0] === '' || !Number.isInteger(components) || components < 1 || !/^(float32(q\d+)?|uint8|int16|int32)$/.test(parts[2]))
			throw new Error(`X-Attributes entry '${entry}' is not name:components:encoding (float32[qN], uint8, int16, int32)`);
		return { name: parts[0], components, encoding: parts[2], uniqueId: k + 1 };
	});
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

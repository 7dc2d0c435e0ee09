// The viewport's flipbook policy: on a software rasteriser a 50k-vertex frame costs far more to
// draw than to copy, so the viewport keeps the image it drew of each frame while playing and
// shows it again on the next pass (as the flipbook or "playblast" of animation tools), for as
// long as nothing but the frame changed. These are its pure decisions; js/Flipbook.js holds
// the images. No DOM, no WebGL: node's test runner covers it.

/**
 * Whether a WebGL renderer string names a software rasteriser (Chrome's SwiftShader, Mesa's
 * llvmpipe or softpipe, Windows' basic render driver), where drawing is CPU-bound.
 */
export function isSoftwareRenderer(name) {
	return /swiftshader|llvmpipe|softpipe|software|basic render/i.test(String(name ?? ''));
}

/**
 * How many frame images (RGBA, 8 bits a channel) of a drawing buffer width x height fit a budget.
 * @returns {number} >= 0; 0 for an empty buffer.
 */
export function imageSlots(budgetBytes, width, height) {
	const bytes = width * height * 4;
	if (!(bytes > 0)) return 0;
	return Math.max(0, Math.floor(budgetBytes / bytes));
}

/**
 * The stamp of one drawing of a frame: what, besides the scene's look (which the viewport resets
 * the images on), decides its pixels.
 * @param {number} geometryId the drawn geometry's id (a refetched frame has a new one)
 * @param {ArrayLike<number>} viewMatrix the camera's world matrix (16 numbers)
 * @param {ArrayLike<number>} projectionMatrix the camera's projection (16 numbers)
 * @param {number} width drawing buffer size in pixels
 * @param {number} height
 */
export function viewStamp(geometryId, viewMatrix, projectionMatrix, width, height) {
	return { geometryId, view: [...viewMatrix, ...projectionMatrix], width, height };
}

/** Whether an image drawn with stamp `a` shows exactly what drawing with stamp `b` would. */
export function sameStamp(a, b) {
	if (!a || !b || a.geometryId !== b.geometryId || a.width !== b.width || a.height !== b.height) return false;
	if (a.view.length !== b.view.length) return false;
	for (let i = 0; i < a.view.length; ++i) if (a.view[i] !== b.view[i]) return false;
	return true;
}

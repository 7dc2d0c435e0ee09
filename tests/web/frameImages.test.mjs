import { test } from 'node:test';
import assert from 'node:assert/strict';
import { isSoftwareRenderer, imageSlots, viewStamp, sameStamp } from '../../web_client/js/core/frameImages.js';

const identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];

test('software rasterisers are told from GPUs by the renderer string', () => {
	// The strings chromium, Mesa and Windows report (WEBGL_debug_renderer_info).
	assert.equal(isSoftwareRenderer('ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)'), true);
	assert.equal(isSoftwareRenderer('llvmpipe (LLVM 15.0.6, 256 bits)'), true);
	assert.equal(isSoftwareRenderer('ANGLE (Microsoft, Microsoft Basic Render Driver Direct3D11 vs_5_0 ps_5_0)'), true);
	assert.equal(isSoftwareRenderer('ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0, D3D11)'), false);
	assert.equal(isSoftwareRenderer('Apple M1'), false);
	assert.equal(isSoftwareRenderer(undefined), false);
});

test('the image budget holds whole RGBA frames only', () => {
	assert.equal(imageSlots(100 * 100 * 4 * 3, 100, 100), 3);
	assert.equal(imageSlots(100 * 100 * 4 * 3 - 1, 100, 100), 2, 'a partial image does not count');
	assert.equal(imageSlots(1e9, 0, 600), 0, 'no drawing buffer, no images');
	assert.equal(imageSlots(0, 100, 100), 0);
});

test('an image is reused only for the same geometry, camera and buffer size', () => {
	const a = viewStamp(7, identity, identity, 800, 600);
	assert.equal(sameStamp(a, viewStamp(7, identity, identity, 800, 600)), true);
	assert.equal(sameStamp(a, viewStamp(8, identity, identity, 800, 600)), false, 'the frame was refetched');
	const moved = identity.slice();
	moved[12] = 1e-9;
	assert.equal(sameStamp(a, viewStamp(7, moved, identity, 800, 600)), false, 'the camera moved, however little');
	const zoomed = identity.slice();
	zoomed[0] = 2;
	assert.equal(sameStamp(a, viewStamp(7, identity, zoomed, 800, 600)), false, 'the projection changed');
	assert.equal(sameStamp(a, viewStamp(7, identity, identity, 800, 601)), false, 'the canvas was resized');
	assert.equal(sameStamp(a, null), false);
});

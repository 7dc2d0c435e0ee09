// The flipbook of the viewport (policy in core/frameImages.js): the image drawn of each frame,
// kept in a renderbuffer of the WebGL context and copied back into the drawing buffer with
// blitFramebuffer, a copy of pixels where a draw would shade every triangle again. Raw WebGL 2,
// after which three.js's cached GL state is reset.

import { imageSlots, sameStamp } from './core/frameImages.js';

export class Flipbook {
	/**
	 * @param {THREE.WebGLRenderer} renderer its context must be WebGL 2, without MSAA (a blit
	 *   from a multisampled buffer would resolve rather than copy)
	 * @param {number} budgetBytes image memory at most (the images live where the context's
	 *   buffers do: host memory on a software rasteriser)
	 */
	constructor(renderer, budgetBytes) {
		this.renderer = renderer;
		this.gl = renderer.getContext();
		this.budgetBytes = budgetBytes;
		this.images = new Map(); // frame -> {framebuffer, renderbuffer, stamp, width, height}
		this.stats = { shown: 0, captured: 0 }; // read by the benchmark
	}

	/** Copies frame t's image into the drawing buffer if it has one with this stamp. */
	show(t, stamp) {
		const image = this.images.get(t);
		if (!image || !sameStamp(image.stamp, stamp)) return false;
		this.blit(image.framebuffer, null, image.width, image.height);
		this.stats.shown++;
		return true;
	}

	/** Keeps what the drawing buffer holds now as frame t's image (while the budget allows). */
	capture(t, stamp) {
		const gl = this.gl;
		const { width, height } = stamp;
		let image = this.images.get(t);
		if (image && (image.width !== width || image.height !== height)) {
			this.release(t);
			image = undefined;
		}
		if (!image) {
			if (this.images.size >= imageSlots(this.budgetBytes, width, height)) return false;
			const renderbuffer = gl.createRenderbuffer();
			gl.bindRenderbuffer(gl.RENDERBUFFER, renderbuffer);
			gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, width, height);
			const framebuffer = gl.createFramebuffer();
			gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
			gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, renderbuffer);
			image = { framebuffer, renderbuffer, width, height, stamp: null };
			this.images.set(t, image);
		}
		this.blit(null, image.framebuffer, width, height);
		image.stamp = stamp;
		this.stats.captured++;
		return true;
	}

	/** Drops every image (the scene's look changed: another camera, colours, overlays, size). */
	clear() {
		for (const t of [...this.images.keys()]) this.release(t);
	}

	release(t) {
		const image = this.images.get(t);
		if (!image) return;
		this.gl.deleteFramebuffer(image.framebuffer);
		this.gl.deleteRenderbuffer(image.renderbuffer);
		this.images.delete(t);
	}

	blit(from, to, width, height) {
		const gl = this.gl;
		gl.bindFramebuffer(gl.READ_FRAMEBUFFER, from);
		gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, to);
		gl.disable(gl.SCISSOR_TEST); // the scissor box would clip the blit
		gl.blitFramebuffer(0, 0, width, height, 0, 0, width, height, gl.COLOR_BUFFER_BIT, gl.NEAREST);
		gl.bindFramebuffer(gl.FRAMEBUFFER, null);
		this.renderer.resetState();
	}
}

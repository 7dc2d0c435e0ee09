// What the browser tests and the benchmark share: a real stsculpt-server on a free port with a
// temporary state dir, and Debian's chromium headless through playwright-core, every file either
// writes kept in one temporary folder.

import path from 'node:path';
import { chromium } from 'playwright-core';
import { repoRoot, serverBin, scratch, startServer } from './server.mjs';

export { repoRoot, serverBin, scratch, startServer };
export const chromiumBin = process.env.STSCULPT_CHROMIUM ?? '/usr/bin/chromium';

// The flags that make WebGL 2 run on SwiftShader without a GPU or a display (shared/notes/dependencies.md).
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
	'--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];

/** Launches chromium headless with a fresh profile inside the scratch folder. */
export async function launchBrowser(work, viewport = { width: 1280, height: 800 }) {
	const context = await chromium.launchPersistentContext(path.join(work.dir, 'profile'), {
		executablePath: chromiumBin,
		args: CHROMIUM_ARGS,
		env: work.env,
		viewport,
		timeout: 60000,
	});
	// Waits on the server (a copy, a paste's frames) take several times longer when the suite
	// runs the server under ASan than playwright's default 30 s allows.
	context.setDefaultTimeout(120000);
	const page = context.pages()[0] ?? (await context.newPage());
	return { context, page };
}

/**
 * Runs in the page: the canvas read back into a small grid, each pixel classified by colour.
 * The page's renderer keeps its drawing buffer, so drawImage reads what was last drawn.
 */
export function readCanvasClasses(page, gridWidth = 320) {
	return page.evaluate((gw) => {
		const src = window.__stsculpt.viewport.canvas;
		const gh = Math.max(1, Math.round((gw * src.height) / src.width));
		const c = document.createElement('canvas');
		c.width = gw;
		c.height = gh;
		const g = c.getContext('2d', { willReadFrequently: true });
		g.drawImage(src, 0, 0, gw, gh);
		const data = g.getImageData(0, 0, gw, gh).data;
		const counts = { background: 0, surface: 0, region: 0, selected: 0, other: 0 };
		const region = [];
		const selected = [];
		const surface = [];
		for (let i = 0; i < gw * gh; ++i) {
			const r = data[4 * i], gg = data[4 * i + 1], b = data[4 * i + 2];
			const x = i % gw, y = Math.floor(i / gw);
			// Clear colour 0x1b1f27; region orange; selected magenta; the plain surface blue-grey.
			if (Math.abs(r - 0x1b) < 6 && Math.abs(gg - 0x1f) < 6 && Math.abs(b - 0x27) < 6) counts.background++;
			else if (r > 100 && b > 100 && gg < 0.6 * Math.min(r, b)) { counts.selected++; selected.push([x, y]); }
			else if (r > 100 && r > 1.3 * gg && gg > 1.5 * b) { counts.region++; region.push([x, y]); }
			else if (b >= r) { counts.surface++; surface.push([x, y]); }
			else counts.other++;
		}
		const rect = src.getBoundingClientRect();
		return { counts, region, selected, surface, grid: [gw, gh], rect: { left: rect.left, top: rect.top, width: rect.width, height: rect.height } };
	}, gridWidth);
}

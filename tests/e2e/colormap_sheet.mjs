// Renders the curvature colour map of one detected frame in the browser editor, once per server
// and client configuration given, for comparing how frames look (a picture, not a test):
//   node tests/e2e/colormap_sheet.mjs OUT_DIR SOURCE FRAME [label:server-bin:web-root:draco-attribute-bits ...]
// SOURCE is a sequence under ../shared/data. Each configuration writes OUT_DIR/<label>-<mode>.png
// for the signed and the magnitude map.
import path from 'node:path';
import { repoRoot, scratch, startServer, launchBrowser } from './harness.mjs';

const [outDir, source, frameText, ...configs] = process.argv.slice(2);
const frame = Number(frameText);
for (const config of configs) {
	const [label, bin, webRoot, bits] = config.split(':');
	const work = scratch();
	const server = await startServer(work, { dataRoot: path.join(repoRoot, '../shared/data'), demo: false, webRoot, args: ['--draco-attribute-bits', bits], bin });
	const load = await server.api('POST', '/animations', { name: source, source });
	for (let state = ''; state !== 'done';) {
		await new Promise((r) => setTimeout(r, 300));
		state = (await server.api('GET', `/jobs/${load.body.job}`)).body.state;
		if (state === 'failed') throw new Error(`loading ${source} failed`);
	}
	const detect = await server.api('PUT', `/animations/${load.body.id}/detection`, {});
	for (let state = detect.status === 200 ? 'done' : ''; state !== 'done';) {
		await new Promise((r) => setTimeout(r, 300));
		state = (await server.api('GET', `/jobs/${detect.body.job}`)).body.state;
	}
	const { context, page } = await launchBrowser(work, { width: 900, height: 700 });
	await page.goto(`${server.url}/?token=${server.token}`);
	await page.waitForFunction(() => window.__stsculpt && window.__stsculpt.ready, null, { timeout: 120000 });
	await page.evaluate((id) => window.__stsculpt.editor.openAnimation(id), load.body.id);
	for (const mode of ['curvature', 'magnitude']) {
		await page.evaluate(([t, m]) => {
			const { editor } = window.__stsculpt;
			editor.display.mode = m;
			editor.display.showRegion = false;
			editor.signals.displayChanged.dispatch(editor.display);
			editor.setFrame(t);
		}, [frame, mode]);
		await page.waitForFunction((t) => {
			const h = window.__stsculpt;
			const e = h.cache.entries.get(t);
			return e && e.attributes.includes('curvature') && !h.cache.stale.has(t) && h.viewport.drawnFrame === t;
		}, frame, { timeout: 120000 });
		await page.evaluate(() => new Promise((r) => { window.__stsculpt.viewport.render(); requestAnimationFrame(() => requestAnimationFrame(r)); }));
		await page.locator('canvas').first().screenshot({ path: path.join(outDir, `${label}-${mode}.png`) });
	}
	await context.close();
	await server.stop();
	work.remove();
	console.log(`${label}: done`);
}

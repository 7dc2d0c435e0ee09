// Durable editing in the browser (issue 18): a paste made on the demo animation, the server
// stopped with SIGTERM (as systemd does on an upgrade) and started again on the same state dir,
// the page reloaded: the same animation and paste are there under the same ids and revision,
// and the paste panel goes on editing that paste (a PATCH from the page, checked on the server).

import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { repoRoot, scratch, startServer, launchBrowser } from './harness.mjs';

const READY_MS = 120000;

describe('browser editor across a server restart', { timeout: 600000 }, () => {
	let work, server, browser, page;

	before(async () => {
		work = scratch();
		server = await startServer(work);
		browser = await launchBrowser(work);
		page = browser.page;
		page.setDefaultTimeout(READY_MS);
		page.setDefaultNavigationTimeout(READY_MS);
	});

	after(async () => {
		if (browser) await browser.context.close();
		if (server) await server.stop();
		if (work) work.remove();
	});

	const open = async () => {
		await page.goto(`${server.url}/?token=${server.token}`);
		await page.waitForFunction(() => window.__stsculpt && window.__stsculpt.ready && window.__stsculpt.editor.animationId, null, { timeout: READY_MS });
	};

	it('reloads after a restart and goes on editing the same paste', async () => {
		await open();
		// The page detects the demo's features when it first opens it: that change ends first (under
		// ASan it can outlast the paste below, and its revision would come after the one read).
		await page.waitForFunction(() => window.__stsculpt.editor.detected, null, { timeout: READY_MS });
		const id = await page.evaluate(() => window.__stsculpt.editor.animationId);
		// A clip and a paste through the API (the browser tests of editor.test.mjs make them by hand).
		const clipBytes = readFileSync(path.join(repoRoot, 'tests/data/clips/v1_0_small.stsclip'));
		const imported = await fetch(`${server.url}/api/v1/clips/import`, {
			method: 'POST',
			headers: { Authorization: `Bearer ${server.token}`, 'Content-Type': 'application/octet-stream' },
			body: clipBytes,
		});
		assert.equal(imported.status, 201);
		const clip = (await imported.json()).id;
		const pasted = await server.api('POST', `/animations/${id}/pastes`, { clip, start_frame: 3 });
		assert.equal(pasted.status, 201, JSON.stringify(pasted.body));
		const before = (await server.api('GET', `/animations/${id}`)).body;

		await server.stop();
		server = await startServer(work);  // same state dir; --demo does not load a second copy
		const list = (await server.api('GET', '/animations')).body;
		assert.deepEqual(list.map((a) => a.id), [id], 'the demo animation is back, once');
		assert.equal(list[0].revision, before.revision);

		await open();  // the new server's address: the page is loaded again
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.animationId), id);
		await page.waitForFunction((pid) => window.__stsculpt.editor.pastes.some((p) => p.id === pid), pasted.body.id);
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.revision), before.revision);

		await page.locator('#paste-list li').first().click();
		const patched = page.waitForResponse((r) => r.url().includes(`/pastes/${pasted.body.id}`) && r.request().method() === 'PATCH');
		await page.locator('#start-frame').fill('7');
		await page.locator('#start-frame').press('Enter');
		assert.equal((await patched).status(), 200);
		const onServer = (await server.api('GET', `/animations/${id}/pastes`)).body;
		assert.equal(onServer.length, 1);
		assert.equal(onServer[0].id, pasted.body.id);
		assert.equal(onServer[0].start_frame, 7);
		assert.equal((await server.api('GET', `/animations/${id}`)).body.revision, before.revision + 1);
	});
});

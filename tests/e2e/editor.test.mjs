// The browser editor end to end: a real stsculpt-server with the demo sample, Debian's chromium
// headless (SwiftShader WebGL), and the page doing what a user does. Drawing is checked on canvas
// pixels read back from WebGL, edits on what the server answers. Screenshots: tests/artifacts/e2e/.

import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import path from 'node:path';
import { repoRoot, scratch, startServer, launchBrowser, readCanvasClasses } from './harness.mjs';
import { trajectoryOffset } from '../../web_client/js/core/trajectory.js';

const artifacts = path.join(repoRoot, 'tests/artifacts/e2e');
const READY_MS = 120000; // three.js, the Draco decoder and a detection on a loaded 2-core machine

describe('browser editor', { timeout: 840000 }, () => {
	let work, server, browser, page;
	const pageErrors = [];
	const shot = (name) => page.screenshot({ path: path.join(artifacts, `${name}.png`) });

	/** Clusters of highlighted pixels: the window point nearest the middle of the largest one. */
	function clickPoints(read, key) {
		const pts = read[key];
		const [gw] = read.grid;
		const scale = read.rect.width / gw;
		if (pts.length === 0) return [];
		const cx = pts.reduce((s, p) => s + p[0], 0) / pts.length;
		const cy = pts.reduce((s, p) => s + p[1], 0) / pts.length;
		// Nearest-to-centroid first, then spread out: a ring-shaped region may have a hole in its middle.
		const sorted = [...pts].sort((a, b) => Math.hypot(a[0] - cx, a[1] - cy) - Math.hypot(b[0] - cx, b[1] - cy));
		const picks = [];
		for (let i = 0; i < sorted.length && picks.length < 8; i += Math.max(1, Math.floor(sorted.length / 8))) picks.push(sorted[i]);
		return picks.map(([x, y]) => ({ x: read.rect.left + (x + 0.5) * scale, y: read.rect.top + (y + 0.5) * scale }));
	}

	/** Waits until the playhead's frame is decoded at the animation's current revision and drawn. */
	async function waitFrameCurrent() {
		await page.waitForFunction(() => {
			const h = window.__stsculpt;
			const e = h.cache.entries.get(h.editor.frame);
			return e && !h.cache.stale.has(h.editor.frame) && e.revision === h.editor.revision && h.viewport.drawnFrame === h.editor.frame;
		}, null, { timeout: READY_MS });
		// One more render so the read-back shows that geometry.
		await page.evaluate(() => new Promise((r) => {
			window.__stsculpt.viewport.render();
			requestAnimationFrame(() => requestAnimationFrame(r));
		}));
	}

	const blurInputs = () => page.evaluate(() => document.activeElement && document.activeElement.blur());

	/**
	 * Hovers spots around the gizmo's centre (nearest first) until one is on a handle of the
	 * current mode whose name passes `wanted`; returns that window point and the handle.
	 */
	async function findGizmoHandle(wanted, minRadius = 0) {
		const centre = await page.evaluate(() => {
			const h = window.__stsculpt;
			return h.viewport.screenOf(h.viewport.proxyPosition());
		});
		for (let r = minRadius; r <= 120; r += 4) {
			for (let a = 0; a < 360; a += r === 0 ? 360 : 15) {
				const x = centre.x + r * Math.cos((a * Math.PI) / 180);
				const y = centre.y + r * Math.sin((a * Math.PI) / 180);
				await page.mouse.move(x, y);
				const axis = await page.evaluate(() => window.__stsculpt.viewport.gizmo.axis);
				if (axis !== null && wanted(axis)) return { x, y, axis, dx: x - centre.x, dy: y - centre.y };
			}
		}
		throw new Error('no gizmo handle found around the paste');
	}

	/** Presses on a point and drags it by (dx, dy) in steps, as a hand would. */
	async function dragBy(from, dx, dy, steps = 10) {
		await page.mouse.move(from.x, from.y);
		await page.mouse.down();
		for (let k = 1; k <= steps; ++k) await page.mouse.move(from.x + (dx * k) / steps, from.y + (dy * k) / steps);
		await page.mouse.up();
	}

	before(async () => {
		mkdirSync(artifacts, { recursive: true });
		work = scratch();
		server = await startServer(work);
		({ page } = browser = await launchBrowser(work));
		page.on('pageerror', (e) => pageErrors.push(e.message));
		// Every wait, navigation and click is generous: CI is a loaded 2-core machine without a GPU.
		page.setDefaultTimeout(READY_MS);
		page.setDefaultNavigationTimeout(READY_MS);
	});

	after(async () => {
		if (browser) await browser.context.close();
		if (server) await server.stop();
		if (work) work.remove();
	});

	it('opens with the token, shows the demo animation and draws its first frame', async () => {
		await page.goto(`${server.url}/?token=${server.token}`);
		await page.waitForFunction(() => window.__stsculpt && window.__stsculpt.ready, null, { timeout: READY_MS });
		assert.ok(!page.url().includes('token='), 'the token is taken out of the address bar');
		assert.match(await page.locator('#animation-select option:checked').textContent(), /splash-flip-32/);
		await waitFrameCurrent();
		const read = await readCanvasClasses(page);
		const total = read.grid[0] * read.grid[1];
		assert.ok(read.counts.background < total * 0.97, `the liquid covers part of the canvas: ${JSON.stringify(read.counts)}`);
		assert.ok(read.counts.background > total * 0.2, 'and the camera frames it with room around it');
		await shot('01-opened');
	});

	it('plays the 30 frames and draws each one (canvas pixels per drawn frame)', async () => {
		// Each drawn frame: the share of non-background pixels and a hash of a small read-back.
		await page.evaluate(() => {
			const h = window.__stsculpt;
			h.pixelLog = new Map();
			const c = document.createElement('canvas');
			c.width = 96;
			c.height = 60;
			const g = c.getContext('2d', { willReadFrequently: true });
			h.editor.signals.frameDrawn.add((t) => {
				g.drawImage(h.viewport.canvas, 0, 0, c.width, c.height);
				const d = g.getImageData(0, 0, c.width, c.height).data;
				let lit = 0, hash = 2166136261;
				for (let i = 0; i < d.length; i += 4) {
					if (Math.abs(d[i] - 0x1b) > 6 || Math.abs(d[i + 1] - 0x1f) > 6 || Math.abs(d[i + 2] - 0x27) > 6) lit++;
					hash = Math.imul(hash ^ (d[i] >> 3), 16777619) ^ (d[i + 1] >> 3);
				}
				h.pixelLog.set(t, { lit: lit / (c.width * c.height), hash: hash >>> 0 });
			});
		});
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.frames), 30);
		await blurInputs();
		await page.keyboard.press('Space');
		await page.waitForFunction(() => window.__stsculpt.pixelLog.size >= 30, null, { timeout: READY_MS * 2 });
		await page.keyboard.press('Space');
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.playing), false, 'space pauses again');
		const log = await page.evaluate(() => [...window.__stsculpt.pixelLog.entries()]);
		assert.equal(log.length, 30);
		for (const [t, { lit }] of log) assert.ok(lit > 0.02, `frame ${t} draws the liquid (lit share ${lit})`);
		const distinct = new Set(log.map(([, v]) => v.hash)).size;
		assert.ok(distinct >= 20, `the liquid moves: ${distinct} distinct images over 30 frames`);
		const cache = await page.evaluate(() => ({ inFlight: window.__stsculpt.cache.inFlight.size, max: window.__stsculpt.cache.maxInFlight }));
		assert.ok(cache.inFlight <= cache.max, 'requests in flight stay bounded');
		await shot('02-played');
	});

	it('on SwiftShader a later pass shows the images of the first, the same pixels as drawing live', async () => {
		const result = await page.evaluate(async () => {
			const { editor, viewport } = window.__stsculpt;
			const images = viewport.images;
			if (!images) return { renderer: viewport.rendererName };
			const c = document.createElement('canvas');
			c.width = viewport.canvas.width;
			c.height = viewport.canvas.height;
			const g = c.getContext('2d', { willReadFrequently: true });
			const drawnAt = (t, change) => new Promise((resolve) => {
				const off = editor.signals.frameDrawn.add((f) => f === t && (off(), resolve()));
				change();
			});
			const pixels = () => {
				g.drawImage(viewport.canvas, 0, 0);
				let hash = 2166136261;
				for (const byte of g.getImageData(0, 0, c.width, c.height).data) hash = Math.imul(hash ^ byte, 16777619);
				return hash >>> 0;
			};
			// One pass while playing takes the images (every frame is cached by now).
			const startFrame = editor.frame;
			editor.setPlaying(false);
			await drawnAt(0, () => (editor.frame === 0 ? viewport.render() : editor.setFrame(0)));
			editor.fps = 1000;
			const passDone = drawnAt(editor.frames - 1, () => editor.setPlaying(true));
			await passDone;
			editor.setPlaying(false);
			editor.fps = 24;
			const frames = [3, 17, 28];
			const flipbook = [];
			for (const t of frames) {
				const shown = images.stats.shown;
				await drawnAt(t, () => editor.setFrame(t));
				flipbook.push({ t, fromImage: images.stats.shown === shown + 1, hash: pixels() });
			}
			viewport.useFlipbook(false);
			const live = [];
			for (const t of frames) {
				await drawnAt(t, () => editor.setFrame(t));
				live.push(pixels());
			}
			viewport.useFlipbook(true);
			// The playhead back where the tests after this one expect it.
			await drawnAt(startFrame, () => (editor.frame === startFrame ? viewport.render() : editor.setFrame(startFrame)));
			return { flipbook, live };
		});
		assert.ok(result.flipbook, `SwiftShader keeps a flipbook (renderer: ${result.renderer})`);
		result.flipbook.forEach(({ t, fromImage, hash }, k) => {
			assert.ok(fromImage, `frame ${t} is shown from its image`);
			assert.equal(hash, result.live[k], `frame ${t}: the image has the pixels a live draw has`);
		});
	});

	it('moving γ changes the highlighted region', async () => {
		// The plain surface colour makes region pixels unambiguous (the curvature map has reds).
		await page.locator('#show-curvature').uncheck();
		await page.evaluate(() => window.__stsculpt.editor.setFrame(17));
		await waitFrameCurrent();
		const before = await readCanvasClasses(page);
		const detected = page.waitForResponse((r) => r.url().includes('/detection') && r.request().method() === 'PUT', { timeout: READY_MS });
		await page.locator('#gamma').fill('8');
		assert.equal((await detected).status(), 200);
		await page.waitForFunction(() => window.__stsculpt.editor.detection.gamma === 8 && !document.querySelector('.busy:not([hidden])'), null, { timeout: READY_MS });
		await waitFrameCurrent();
		const lower = await readCanvasClasses(page);
		const highlighted = (r) => r.counts.region + r.counts.selected;
		assert.ok(highlighted(lower) > highlighted(before) * 1.2 + 20,
			`a lower γ selects more of the surface: ${highlighted(before)} -> ${highlighted(lower)} highlighted pixels`);
		await shot('03-gamma-8');
		await page.locator('#gamma').fill('25');
		await page.waitForFunction(() => window.__stsculpt.editor.detection.gamma === 25 && !document.querySelector('.busy:not([hidden])'), null, { timeout: READY_MS });
		await waitFrameCurrent();
		const back = await readCanvasClasses(page);
		assert.ok(Math.abs(highlighted(back) - highlighted(before)) <= Math.max(10, 0.05 * highlighted(before)), 'γ back to 25 gives the first region back');
	});

	let picked;
	it('clicking the canvas picks a feature; the server reports it and it is highlighted', async () => {
		const read = await readCanvasClasses(page);
		const points = clickPoints(read, 'region');
		assert.ok(points.length > 0, 'frame 17 shows some region to click');
		for (const p of points) {
			const response = page.waitForResponse((r) => r.url().endsWith('/pick'), { timeout: READY_MS });
			await page.mouse.click(p.x, p.y);
			const body = await (await response).json();
			if (body.feature !== null) {
				picked = body;
				break;
			}
		}
		assert.ok(picked, 'one of the clicks hit a feature');
		assert.ok(picked.start <= 17 && 17 <= picked.end, `the feature spans the frame clicked: ${JSON.stringify(picked)}`);
		assert.deepEqual(await page.evaluate(() => window.__stsculpt.editor.selection), [picked.feature]);
		await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
		const after = await readCanvasClasses(page);
		assert.ok(after.counts.selected > 10, `the selected feature is drawn highlighted: ${JSON.stringify(after.counts)}`);
		assert.equal(await page.locator(`#feature-list tr.selected[data-feature="${picked.feature}"]`).count(), 1);
		await shot('04-picked');
		// What is copied below: the longest feature listed that spans frame 17, chosen in the list
		// (the paste's timing and keys need a clip of several frames; a click may hit a droplet).
		const longest = await page.evaluate(() => window.__stsculpt.editor.features
			.filter((f) => f.start <= 17 && 17 <= f.end && !f.noise)
			.reduce((a, f) => (!a || f.end - f.start > a.end - a.start ? f : a), null));
		assert.ok(longest && longest.end - longest.start + 1 >= 8, `a feature of 8 frames or more at frame 17: ${JSON.stringify(longest && { start: longest.start, end: longest.end })}`);
		await page.locator(`#feature-list tr[data-feature="${longest.id}"]`).click();
		assert.deepEqual(await page.evaluate(() => window.__stsculpt.editor.selection), [longest.id]);
	});

	let original;
	it('copy, paste, a gizmo drag moves the paste, undo puts it back', async () => {
		await blurInputs();
		const copied = page.waitForResponse((r) => r.url().endsWith('/api/v1/clips') && r.request().method() === 'POST');
		await page.keyboard.press('Control+c');
		assert.equal((await copied).status(), 201);
		const pasted = page.waitForResponse((r) => r.url().endsWith('/pastes') && r.request().method() === 'POST');
		await page.keyboard.press('Control+v');
		assert.equal((await pasted).status(), 201);
		await page.waitForFunction(() => window.__stsculpt.editor.selectedPaste !== null);
		let list = await server.api('GET', `/animations/${await page.evaluate(() => window.__stsculpt.editor.animationId)}/pastes`);
		assert.equal(list.status, 200);
		assert.equal(list.body.length, 1, 'the server has the paste');
		original = list.body[0].position;
		await waitFrameCurrent();
		await shot('05-pasted');

		// Drag the gizmo's centre handle (free move in the view plane) 90 px right and 40 px up.
		const start = await page.evaluate(() => {
			const h = window.__stsculpt;
			return h.viewport.screenOf(h.viewport.proxyPosition());
		});
		const patched = page.waitForResponse((r) => r.url().includes('/pastes/') && r.request().method() === 'PATCH', { timeout: READY_MS });
		await page.mouse.move(start.x, start.y);
		await page.mouse.move(start.x + 1, start.y);
		await page.mouse.down();
		for (let k = 1; k <= 10; ++k) await page.mouse.move(start.x + 9 * k, start.y - 4 * k);
		await page.mouse.up();
		assert.equal((await patched).status(), 200);
		const id = await page.evaluate(() => window.__stsculpt.editor.animationId);
		list = await server.api('GET', `/animations/${id}/pastes`);
		const moved = list.body[0].position;
		const distance = Math.hypot(...moved.map((v, i) => v - original[i]));
		assert.ok(distance > 1e-3, `the server's paste moved: ${JSON.stringify(original)} -> ${JSON.stringify(moved)}`);
		await waitFrameCurrent();
		await shot('06-dragged');

		const undone = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await blurInputs();
		await page.keyboard.press('Control+z');
		assert.equal((await undone).status(), 200);
		list = await server.api('GET', `/animations/${id}/pastes`);
		for (let i = 0; i < 3; ++i) assert.ok(Math.abs(list.body[0].position[i] - original[i]) < 1e-9, `undo restores the position: ${JSON.stringify(list.body[0].position)}`);
		await page.waitForFunction(() => {
			const h = window.__stsculpt;
			const p = h.editor.pastes[0];
			return p && Math.hypot(...h.viewport.proxyPosition().map((v, i) => v - p.position[i])) < 1e-9;
		});
		await shot('07-undone');

		// Rotate mode (the E key): the view ring turns the paste; the server's rotation changes, undo restores it.
		const paste = async () => (await server.api('GET', `/animations/${id}/pastes`)).body[0];
		const identity = (await paste()).rotation;
		assert.deepEqual(identity, [1, 0, 0, 0], 'pasted unrotated');
		await blurInputs();
		await page.keyboard.press('e');
		assert.equal(await page.evaluate(() => window.__stsculpt.viewport.gizmo.mode), 'rotate');
		const ring = await findGizmoHandle((axis) => axis === 'E');
		const rotated = page.waitForResponse((r) => r.url().includes('/pastes/') && r.request().method() === 'PATCH', { timeout: READY_MS });
		await dragBy(ring, 0, 70);
		assert.equal((await rotated).status(), 200);
		const turned = (await paste()).rotation;
		const angle = 2 * Math.acos(Math.min(1, Math.abs(turned[0])));
		assert.ok(angle > 0.05, `the server's paste turned by ${angle} rad: ${JSON.stringify(turned)}`);
		assert.ok(Math.abs(Math.hypot(...turned) - 1) < 1e-5, 'a unit quaternion');
		assert.ok(Math.hypot(...(await paste()).position.map((v, i) => v - original[i])) < 1e-6, 'rotating does not move it');
		await waitFrameCurrent();
		await shot('07b-rotated');
		let undoneAgain = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await undoneAgain).status(), 200);
		const back = (await paste()).rotation;
		for (let i = 0; i < 4; ++i) assert.ok(Math.abs(back[i] - identity[i]) < 1e-6, `undo restores the rotation: ${JSON.stringify(back)}`);
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0]?.rotation[0] > 0.999999);

		// Scale mode (the R key): the centre handle scales uniformly by how much farther from the
		// centre the pointer goes (8 px out to 24 px: about 3 times); undo restores [1, 1, 1].
		await page.keyboard.press('r');
		assert.equal(await page.evaluate(() => window.__stsculpt.viewport.gizmo.mode), 'scale');
		const handle = await findGizmoHandle((axis) => axis === 'XYZ', 8);
		const scaled = page.waitForResponse((r) => r.url().includes('/pastes/') && r.request().method() === 'PATCH', { timeout: READY_MS });
		await dragBy(handle, 2 * handle.dx, 2 * handle.dy);
		assert.equal((await scaled).status(), 200);
		const grown = (await paste()).scale;
		assert.ok(grown.every((v) => Math.abs(v - grown[0]) < 1e-5), `uniform: ${JSON.stringify(grown)}`);
		assert.ok(Math.abs(grown[0] - 1) > 0.05, `the server's paste scale changed: ${JSON.stringify(grown)}`);
		await waitFrameCurrent();
		await shot('07c-scaled');
		undoneAgain = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await undoneAgain).status(), 200);
		for (const v of (await paste()).scale) assert.ok(Math.abs(v - 1) < 1e-6, 'undo restores the scale');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0]?.scale.every((v) => Math.abs(v - 1) < 1e-6));
		await page.keyboard.press('w');
		assert.equal(await page.evaluate(() => window.__stsculpt.viewport.gizmo.mode), 'translate');
	});

	it('a refused request is shown to the user in words', async () => {
		// Two undos more: the paste goes, then there is nothing left and the server answers 409.
		await page.keyboard.press('Control+z');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes.length === 0);
		const refused = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await refused).status(), 409);
		await page.waitForFunction(() => document.querySelector('#message.error'));
		assert.match(await page.locator('#message').textContent(), /^Could not undo: not possible right now/);
		await page.keyboard.press('Control+Shift+z');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes.length === 1);
	});

	it('the help overlay lists the shortcuts', async () => {
		await page.keyboard.press('?');
		assert.equal(await page.locator('#help').isVisible(), true);
		for (const keys of ['Space', 'Ctrl+Z', 'Ctrl+Shift+Z', 'Ctrl+C', 'Ctrl+X', 'Ctrl+V', 'Delete']) {
			const listed = await page.locator('#help kbd').allTextContents();
			assert.ok(listed.includes(keys), `${keys} is listed`);
		}
		await shot('08-help');
		await page.keyboard.press('?');
		assert.equal(await page.locator('#help').isVisible(), false);
	});

	it('export finishes with a progress bar and a zip to download', async () => {
		await page.locator('#export-format').selectOption('ply');
		await page.locator('#export').click();
		await page.waitForFunction(() => !document.querySelector('#export-download').hidden, null, { timeout: READY_MS * 2 });
		assert.equal(await page.locator('#export-progress').evaluate((p) => p.value), 1);
		const href = await page.locator('#export-download').getAttribute('href');
		const res = await fetch(new URL(href, server.url));
		assert.equal(res.status, 200);
		const bytes = new Uint8Array(await res.arrayBuffer());
		assert.deepEqual([...bytes.slice(0, 2)], [0x50, 0x4b], 'a zip');
		await shot('09-exported');
	});

	const animationId = () => page.evaluate(() => window.__stsculpt.editor.animationId);
	const pasteOnServer = async () => (await server.api('GET', `/animations/${await animationId()}/pastes`)).body[0];

	it('start frame, time scale and fades are PATCHed from the paste panel', async () => {
		await page.locator('#paste-list li').first().click();
		for (const [field, id, value] of [['start_frame', '#start-frame', '12'], ['time_scale', '#time-scale', '0.5'], ['fade_in', '#fade-in', '2'], ['fade_out', '#fade-out', '3']]) {
			const patched = page.waitForResponse((r) => r.url().includes('/pastes/') && r.request().method() === 'PATCH');
			await page.locator(id).fill(value);
			await page.locator(id).press('Enter');
			assert.equal((await patched).status(), 200, field);
			assert.equal((await pasteOnServer())[field], Number(value), field);
			await page.waitForFunction(([f, v]) => window.__stsculpt.editor.pastes[0][f] === v, [field, Number(value)]);
		}
	});

	const patchOf = () => page.waitForResponse((r) => r.url().includes('/pastes/') && r.request().method() === 'PATCH', { timeout: READY_MS });

	it('keys for position, rotation and weight, linear or smooth, reach the server; delete removes the selected key; undo brings it back', async () => {
		await page.evaluate(() => window.__stsculpt.editor.setFrame(16));
		const keyHere = async (channel, interpolation, weight) => {
			await page.locator('#key-channel').selectOption(channel);
			await page.locator('#key-interpolation').selectOption(interpolation);
			if (weight !== undefined) await page.locator('#key-weight').fill(String(weight));
			const keyed = patchOf();
			await page.locator('#key-here').click();
			assert.equal((await keyed).status(), 200, `key ${channel}`);
		};
		await keyHere('position', 'linear');
		let p = await pasteOnServer();
		assert.equal(p.keys.position.keys.length, 1);
		assert.equal(p.keys.position.keys[0][0], 2, 'clip time (16 - 12) * 0.5');
		assert.deepEqual(p.keys.position.keys[0][1].map((v) => v.toFixed(5)), p.position.map((v) => v.toFixed(5)), 'the paste\'s position');
		await keyHere('rotation', 'smooth');
		await page.evaluate(() => window.__stsculpt.editor.setFrame(20));
		await keyHere('weight', 'smooth', 0.5);
		p = await pasteOnServer();
		assert.deepEqual(p.keys.rotation, { interpolation: 'smooth', keys: [[2, p.rotation]] });
		assert.deepEqual(p.keys.weight, { interpolation: 'smooth', keys: [[4, 0.5]] });
		assert.equal(p.keys.position.keys.length, 1, 'other curves stay');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys?.weight);

		// The curve's interpolation is changed in its row of the key list.
		const relinear = patchOf();
		await page.locator('#keys select.key-interpolation[data-channel="weight"]').selectOption('linear');
		assert.equal((await relinear).status(), 200);
		assert.equal((await pasteOnServer()).keys.weight.interpolation, 'linear');

		// The timeline draws the paste's span (selected: light green) with the key marks on it
		// (the playhead, drawn over them, moved out of the way).
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys?.weight?.interpolation === 'linear');
		await page.evaluate(() => window.__stsculpt.editor.setFrame(5));
		const track = await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(() => {
			const c = document.querySelector('#track');
			const g = c.getContext('2d');
			const frames = window.__stsculpt.editor.frames;
			const column = (t) => {
				const x = Math.floor(((t + 0.5) / frames) * c.width);
				const out = [];
				for (let y = 0; y < c.height; ++y) out.push([...g.getImageData(x, y, 1, 1).data.slice(0, 3)]);
				return out;
			};
			const r = c.getBoundingClientRect();
			resolve({ inside: column(18), key: column(20), before: column(3), rect: { left: r.left, top: r.top }, keyX: Math.floor(((20 + 0.5) / frames) * c.width) });
		}))));
		const has = (col, rgb) => col.some((px) => px.every((v, i) => Math.abs(v - rgb[i]) <= 2));
		assert.ok(has(track.inside, [0x7f, 0xff, 0x7f]), 'frame 18 lies in the selected paste\'s bar');
		assert.ok(!has(track.before, [0x7f, 0xff, 0x7f]), 'frame 3 is before the paste (it starts at 12)');
		assert.ok(has(track.key, [0xc5, 0x8c, 0xff]), 'the weight key is marked at frame 20');
		await shot('10-keys');

		// Clicking the weight key's mark on the timeline selects that key and moves the playhead to it.
		const markY = track.key.findIndex((px) => px.every((v, i) => Math.abs(v - [0xc5, 0x8c, 0xff][i]) <= 2));
		await page.mouse.click(track.rect.left + track.keyX, track.rect.top + markY + 1);
		assert.deepEqual(await page.evaluate(() => window.__stsculpt.editor.selectedKey), { pasteId: p.id, channel: 'weight', t: 4 });
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.frame), 20);
		await page.waitForFunction(() => document.querySelector('#keys button.key.selected[data-channel="weight"]'));

		// Select the rotation key in the list; the delete key removes it and only it.
		await page.locator('#keys button.key[data-channel="rotation"]').click();
		assert.deepEqual(await page.evaluate(() => window.__stsculpt.editor.selectedKey), { pasteId: p.id, channel: 'rotation', t: 2 });
		const deleted = patchOf();
		await page.keyboard.press('Delete');
		assert.equal((await deleted).status(), 200);
		p = await pasteOnServer();
		assert.ok(!p.keys.rotation, `the rotation curve is gone: ${JSON.stringify(p.keys)}`);
		assert.equal(p.keys.weight.keys.length, 1);
		assert.equal(p.keys.position.keys.length, 1);
		assert.equal((await server.api('GET', `/animations/${await animationId()}/pastes`)).body.length > 0, true, 'the paste stays');
		await page.waitForFunction(() => window.__stsculpt.editor.selectedKey === null);
		const undone = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await undone).status(), 200);
		assert.deepEqual((await pasteOnServer()).keys.rotation.keys.map((k) => k[0]), [2], 'undo restores the key');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys?.rotation);
	});

	it('any point of the trajectory path is dragged in the view plane; the server keys that clip frame; undo restores it', async () => {
		// At the playhead, the gizmo holds the path point (clip frame (16 - 12) * 0.5 = 2).
		await page.evaluate(() => window.__stsculpt.editor.setFrame(16));
		await page.locator('#edit-trajectory').check();
		const start = await page.evaluate(() => window.__stsculpt.viewport.screenOf(window.__stsculpt.viewport.proxyPosition()));
		let patched = patchOf();
		await page.mouse.move(start.x, start.y);
		await page.mouse.move(start.x + 1, start.y);
		await page.mouse.down();
		for (let k = 1; k <= 8; ++k) await page.mouse.move(start.x, start.y - 6 * k);
		await page.mouse.up();
		assert.equal((await patched).status(), 200);
		let p = await pasteOnServer();
		assert.ok('2' in p.trajectory, `clip frame 2 is keyed: ${JSON.stringify(p.trajectory)}`);
		assert.ok(Math.hypot(...p.trajectory['2']) > 1e-3, 'and moved');
		await page.waitForFunction(() => '2' in window.__stsculpt.editor.pastes[0].trajectory);

		// With the playhead before the paste there is no gizmo: grab clip frame 1 (half way along
		// the path to frame 2 now) and drag it 40 px sideways.
		await page.evaluate(() => window.__stsculpt.editor.setFrame(2));
		assert.equal(await page.evaluate(() => window.__stsculpt.viewport.gizmo.object), undefined, 'no gizmo');
		const before = p.trajectory;
		const points = await page.evaluate(() => window.__stsculpt.viewport.pathScreenPoints());
		assert.ok(Math.hypot(points[1].x - points[0].x, points[1].y - points[0].y) > 12, 'frame 1 stands apart from frame 0 on screen');
		assert.ok(Math.hypot(points[1].x - points[2].x, points[1].y - points[2].y) > 12, 'and from frame 2');
		patched = patchOf();
		await dragBy(points[1], 40, 0, 8);
		const body = JSON.parse((await patched).request().postData());
		assert.deepEqual(Object.keys(body), ['trajectory'], 'one PATCH of the trajectory');
		p = await pasteOnServer();
		assert.ok('1' in p.trajectory, `clip frame 1 is keyed: ${JSON.stringify(p.trajectory)}`);
		const halfway = before['2'].map((v, i) => (v + before['0'][i]) / 2);
		assert.ok(Math.hypot(...p.trajectory['1'].map((v, i) => v - halfway[i])) > 1e-3, 'away from where it was on the path');
		for (const k of Object.keys(before)) assert.deepEqual(p.trajectory[k], before[k], `clip frame ${k} stays`);
		// On screen the point went right, where the pointer went.
		await page.waitForFunction(() => '1' in window.__stsculpt.editor.pastes[0].trajectory);
		const moved = await page.evaluate(() => window.__stsculpt.viewport.pathScreenPoints()[1]);
		assert.ok(Math.abs(moved.x - (points[1].x + 40)) < 3 && Math.abs(moved.y - points[1].y) < 3, `drawn under the pointer: ${JSON.stringify(moved)}`);
		await shot('11-trajectory');

		const undone = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await undone).status(), 200);
		assert.deepEqual((await pasteOnServer()).trajectory, before, 'undo restores the trajectory');
		await page.locator('#edit-trajectory').uncheck();
	});

	it('the gizmo shows keyed positions at the playhead; a drag there keys it (one PATCH of the keys); undo restores', async () => {
		const proxy = () => page.evaluate(() => window.__stsculpt.viewport.proxyPosition());
		const near = (a, b, eps) => Math.hypot(...a.map((v, i) => v - b[i])) < eps;
		let p = await pasteOnServer();
		assert.equal(p.keys.position.keys.length, 1, 'position keyed at clip time 2 (frame 16) by the keys test');
		const first = p.keys.position.keys[0][1];
		// A second position key at clip time 4 (frame 20), 0.2 further along x.
		const second = [first[0] + 0.2, first[1], first[2]];
		let patched = patchOf();
		await page.evaluate(([id, v]) => window.__stsculpt.editor.setKey(id, 'position', 4, v), [p.id, second]);
		assert.equal((await patched).status(), 200);
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys.position.keys.length === 2);
		const constant = p.position.slice();
		// The gizmo stands where the server draws the paste: the keyed position plus the
		// trajectory's offset at the clip frame (the trajectory test left clip frame 2 moved).
		const trajectory = p.trajectory;
		const shown = (position, k) => position.map((v, i) => v + trajectoryOffset(trajectory, k)[i]);
		assert.ok(Math.hypot(...trajectoryOffset(trajectory, 3)) > 1e-3, 'the trajectory moves clip frame 3');
		// Frame 18 shows clip time 3: half way between the keys (linear), wherever the constant is.
		await page.evaluate(() => window.__stsculpt.editor.setFrame(18));
		const half = first.map((v, i) => (v + second[i]) / 2);
		assert.ok(near(await proxy(), shown(half, 3), 1e-6), `the gizmo at the keyed midpoint: ${JSON.stringify(await proxy())} vs ${JSON.stringify(half)}`);
		// Frame 14 shows clip time 1, before the first key: held at it.
		await page.evaluate(() => window.__stsculpt.editor.setFrame(14));
		assert.ok(near(await proxy(), shown(first, 1), 1e-6), 'held at the first key before it');
		await waitFrameCurrent();

		// Drag the centre handle there 60 px right: the key at clip time 1 is set, nothing else.
		const start = await page.evaluate(() => window.__stsculpt.viewport.screenOf(window.__stsculpt.viewport.proxyPosition()));
		patched = patchOf();
		await page.mouse.move(start.x, start.y);
		await page.mouse.move(start.x + 1, start.y);
		await page.mouse.down();
		for (let k = 1; k <= 10; ++k) await page.mouse.move(start.x + 6 * k, start.y);
		await page.mouse.up();
		const response = await patched;
		assert.equal(response.status(), 200);
		assert.deepEqual(Object.keys(JSON.parse(response.request().postData())), ['keys'], 'one PATCH of the keys');
		p = await pasteOnServer();
		const position = p.keys.position.keys;
		assert.deepEqual(position.map(([t]) => t), [1, 2, 4], 'a key at the playhead\'s clip time joins the two');
		const dragged = position[0][1];
		assert.ok(!near(dragged, first, 1e-3), `the new key holds the dragged position: ${JSON.stringify(dragged)}`);
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys.position.keys.length === 3);
		assert.ok(near(await proxy(), shown(dragged, 1), 1e-5), 'where the gizmo was dropped, less the trajectory offset');
		assert.deepEqual(p.trajectory, trajectory, 'the trajectory stays');
		assert.ok(near(position[1][1], first, 1e-9) && near(position[2][1], second, 1e-6), 'the other keys stay');
		assert.ok(near(p.position, constant, 1e-9), 'the constant position stays');
		assert.equal(p.keys.rotation.keys.length, 1, 'the other curves stay');
		await shot('11b-keyed-drag');

		let undone = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await blurInputs();
		await page.keyboard.press('Control+z');
		assert.equal((await undone).status(), 200);
		assert.deepEqual((await pasteOnServer()).keys.position.keys.map(([t]) => t), [2, 4], 'undo removes the dragged key');
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys.position.keys.length === 2);
		assert.ok(near(await proxy(), shown(first, 1), 1e-6), 'and the gizmo goes back');
		undone = page.waitForResponse((r) => r.url().endsWith('/undo'));
		await page.keyboard.press('Control+z');
		assert.equal((await undone).status(), 200);
		await page.waitForFunction(() => window.__stsculpt.editor.pastes[0].keys.position.keys.length === 1);
	});

	it('another session\'s change arrives over SSE and updates the page', async () => {
		const before = await page.evaluate(() => window.__stsculpt.editor.revision);
		const p = await pasteOnServer();
		const res = await server.api('PATCH', `/animations/${await animationId()}/pastes/${p.id}`, { position: [p.position[0], p.position[1], p.position[2] + 0.05] });
		assert.equal(res.status, 200);
		await page.waitForFunction((r) => window.__stsculpt.editor.revision === r, res.body.revision, { timeout: READY_MS });
		assert.ok(res.body.revision > before);
		// The server keeps positions in single precision.
		await page.waitForFunction((z) => Math.abs(window.__stsculpt.editor.pastes[0].position[2] - z) < 1e-6, p.position[2] + 0.05);
	});

	it('the feature file exports, imports, and the library saves, finds and pastes a clip', async () => {
		const href = await page.locator('#clip-file').getAttribute('href');
		const file = await fetch(new URL(href, server.url));
		assert.equal(file.status, 200);
		const bytes = Buffer.from(await file.arrayBuffer());
		assert.ok(bytes.length > 100);
		const imported = page.waitForResponse((r) => r.url().endsWith('/clips/import'));
		await page.locator('#import-file').setInputFiles({ name: 'feature.stsclip', mimeType: 'application/octet-stream', buffer: bytes });
		assert.equal((await imported).status(), 201);
		await page.waitForFunction(() => /imported/i.test(document.querySelector('#message').textContent));

		await page.locator('#library-name').fill('drop from the e2e test');
		await page.locator('#library-tags').fill('drop, e2e');
		await page.locator('#library-visibility').selectOption('shared');
		const saved = page.waitForResponse((r) => r.url().endsWith('/api/v1/library') && r.request().method() === 'POST');
		await page.locator('#library-save').click();
		assert.equal((await saved).status(), 201);
		const item = page.locator('#library-items li').first();
		await item.waitFor();
		assert.match(await item.textContent(), /drop from the e2e test.*shared.*drop, e2e/);
		await page.waitForFunction(() => {
			const img = document.querySelector('#library-items img');
			return img && img.complete && img.naturalWidth > 0;
		}, null, { timeout: READY_MS });
		// The owner renames and retags the item and makes it private again after saving it.
		const itemId = await item.getAttribute('data-item');
		await item.locator('.item-name').fill('drop renamed by the e2e test');
		await item.locator('.item-tags').fill('drop, e2e, retagged');
		await item.locator('.item-visibility').selectOption('private');
		const updated = page.waitForResponse((r) => r.url().endsWith(`/library/${itemId}`) && r.request().method() === 'PATCH');
		await item.locator('.item-update').click();
		assert.equal((await updated).status(), 200);
		let stored = (await server.api('GET', `/library/${itemId}`)).body;
		assert.deepEqual(stored.tags, ['drop', 'e2e', 'retagged']);
		assert.equal(stored.visibility, 'private');
		assert.equal(stored.name, 'drop renamed by the e2e test');
		await page.waitForFunction(() => /drop renamed by the e2e test.*private.*retagged/.test(document.querySelector('#library-items li').textContent));
		// A tag over 64 bytes is refused in words, and the item stays as it was.
		await page.locator('#library-items li .item-tags').first().fill(`drop, ${'x'.repeat(65)}`);
		await page.locator('#library-items li .item-visibility').first().selectOption('shared');
		const refused = page.waitForResponse((r) => r.url().endsWith(`/library/${itemId}`) && r.request().method() === 'PATCH');
		await page.locator('#library-items li .item-update').first().click();
		assert.equal((await refused).status(), 400);
		await page.waitForFunction(() => /Could not change the library item/.test(document.querySelector('#message.error')?.textContent ?? ''));
		assert.match(await page.locator('#message').textContent(), /^Could not change the library item: .*tag/);
		stored = (await server.api('GET', `/library/${itemId}`)).body;
		assert.deepEqual([stored.tags, stored.visibility], [['drop', 'e2e', 'retagged'], 'private'], 'the refused update changed nothing');

		await page.locator('#library-q').fill('nothing matches this');
		await page.waitForFunction(() => document.querySelectorAll('#library-items li').length === 0);
		await page.locator('#library-q').fill('e2e');
		await page.waitForFunction(() => document.querySelectorAll('#library-items li').length === 1);
		const count = (await server.api('GET', `/animations/${await animationId()}/pastes`)).body.length;
		const pasted = page.waitForResponse((r) => r.url().endsWith('/pastes') && r.request().method() === 'POST');
		await page.locator('#library-items li button', { hasText: 'paste' }).click();
		assert.equal((await pasted).status(), 201);
		assert.equal((await server.api('GET', `/animations/${await animationId()}/pastes`)).body.length, count + 1);
		await shot('12-library');
	});

	it('the paint brush paints the clicked surface into the region', async () => {
		await page.evaluate(() => window.__stsculpt.editor.setFrame(2));
		await waitFrameCurrent();
		await page.locator('#paint').check();
		const read = await readCanvasClasses(page);
		const points = clickPoints(read, 'surface');
		const painted = page.waitForResponse((r) => r.url().endsWith('/paint'), { timeout: READY_MS });
		await page.mouse.click(points[0].x, points[0].y);
		const res = await painted;
		assert.equal(res.status(), 200);
		const body = JSON.parse(res.request().postData());
		assert.equal(body.frame, 2);
		assert.equal(body.mode, 'add');
		assert.ok(body.radius > 0);
		await page.locator('#paint').uncheck();
	});

	it('each listed feature shows its name or label; the boundary switch lists the domain\'s boundary and hides it again', async () => {
		const id = await animationId();
		const rowTexts = () => page.locator('#feature-list tbody tr td:first-child').allTextContents();
		const offered = (await server.api('GET', `/animations/${id}/features?include_noise=1`)).body;
		const expectedRows = (list) => list.filter((f) => !f.noise).map((f) => f.name || f.label || String(f.id));
		assert.ok(offered.every((f) => ['closed drop', 'splash or crown', 'wave'].includes(f.label)), `labels: ${offered.map((f) => f.label)}`);
		await page.waitForFunction((n) => document.querySelectorAll('#feature-list tbody tr').length >= n, expectedRows(offered).length);
		const before = await rowTexts();
		for (const text of expectedRows(offered)) assert.ok(before.includes(text), `the list shows '${text}': ${before}`);
		assert.ok(!before.includes('boundary'), 'no boundary feature by default');

		const all = (await server.api('GET', `/animations/${id}/features?include_noise=1&include_boundary=1`)).body;
		const walls = all.filter((f) => f.boundary && !f.noise);
		assert.ok(walls.length > 0, 'the demo tank has its wall meniscus as a boundary feature');
		assert.ok(walls.every((f) => f.label === 'boundary'));
		const listed = page.waitForResponse((r) => r.url().includes('/features?') && r.url().includes('include_boundary=1'));
		await page.locator('#show-boundary').check();
		assert.equal((await listed).status(), 200);
		await page.waitForFunction((n) => document.querySelectorAll('#feature-list tbody tr').length === n, before.length + walls.length);
		const withWalls = await rowTexts();
		assert.equal(withWalls.filter((t) => t === 'boundary').length, walls.length, `boundary rows: ${withWalls}`);
		await page.locator('#show-boundary').uncheck();
		await page.waitForFunction((n) => document.querySelectorAll('#feature-list tbody tr').length === n, before.length);
	});

	it('the form loads a sequence from the data root, with progress, and opens it', async () => {
		const old = await animationId();
		await page.evaluate(() => {
			window.__stsculpt.jobLog = [];
			window.__stsculpt.editor.signals.jobProgress.add((j) => window.__stsculpt.jobLog.push(j));
		});
		await page.locator('#load-source').fill('splash-flip-32');
		await page.locator('#load-form button[type=submit]').click();
		await page.waitForFunction((o) => {
			const h = window.__stsculpt;
			return h.editor.animationId && h.editor.animationId !== o && h.editor.animation.frames === 30;
		}, old);
		await waitFrameCurrent();
		const log = await page.evaluate(() => window.__stsculpt.jobLog);
		assert.ok(log.some((j) => j.label === 'load splash-flip-32' && j.state === 'done'), 'the loading job was followed to its end');
		const list = await server.api('GET', '/animations');
		assert.equal(list.body.length, 2);
		assert.equal(await page.locator('#animation-select option:not([value=""])').count(), 2);
		await shot('13-loaded');
		assert.deepEqual(pageErrors, [], 'no uncaught error in the page');
	});

	it('a library clip is placed by clicking a point of another animation\'s surface, and is seated there', async () => {
		// Another animation: a flat plane at z = 0, 2 units wide, as many frames as the demo.
		const created = await server.api('POST', '/animations', { name: 'plane', procedural: { kind: 'plane', size: 2, resolution: 129, frames: 30 } });
		assert.equal(created.status, 202);
		const id = created.body.id;
		for (let k = 0; k < 600 && (await server.api('GET', `/animations/${id}`)).body.state !== 'ready'; ++k) await new Promise((r) => setTimeout(r, 100));
		await page.evaluate(() => window.__stsculpt.animations.refresh());
		await page.locator('#animation-select').selectOption(id);
		await page.waitForFunction((i) => window.__stsculpt.editor.animationId === i, id, { timeout: READY_MS });
		await page.evaluate(() => window.__stsculpt.editor.setFrame(0));
		await waitFrameCurrent();

		// The library item's "place": the next click on the plane pastes it there.
		await page.locator('#library-items li button.place').first().click();
		await page.waitForFunction(() => window.__stsculpt.editor.placing);
		const read = await readCanvasClasses(page);
		const [point] = clickPoints(read, 'surface');
		assert.ok(point, 'the plane is drawn');
		const posted = page.waitForResponse((r) => r.url().endsWith(`/animations/${id}/pastes`) && r.request().method() === 'POST', { timeout: READY_MS });
		await page.mouse.click(point.x, point.y);
		const res = await posted;
		assert.equal(res.status(), 201);
		const sent = JSON.parse(res.request().postData());
		assert.ok(Math.abs(sent.position[2]) < 1e-4 && Math.abs(sent.position[0]) <= 1 && Math.abs(sent.position[1]) <= 1, `the clicked point is on the plane: ${sent.position}`);
		assert.equal(await page.evaluate(() => window.__stsculpt.editor.placing), false);

		// The server's paste has its base there, and the frame shows the feature there: every
		// vertex off the plane comes from the clip's box moved so that its base is on the clicked
		// point (a drop above the plane as high as it was above the pool, a splash on the plane).
		const [paste] = (await server.api('GET', `/animations/${id}/pastes`)).body;
		paste.position.forEach((v, i) => assert.ok(Math.abs(v - sent.position[i]) < 1e-6));
		const clip = (await server.api('GET', `/clips/${paste.clip}`)).body;
		const shift = clip.anchor.map((a, i) => paste.position[i] - a);
		const frame = await server.api('GET', `/animations/${id}/frames/${paste.start_frame}?format=obj`);
		assert.equal(frame.status, 200);
		const off = frame.body.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(/\s+/).slice(1, 4).map(Number)).filter((v) => Math.abs(v[2]) > 1e-4);
		assert.ok(off.length > 10, `the paste shows in frame ${paste.start_frame}: ${off.length} vertices off the plane`);
		// Seating moves a vertex along the clip's up only (by the target's height under it), so
		// each one lies on a line along up through the placed box: some t has v - t up inside it.
		const margin = 0.02;
		for (const v of off) {
			let lo = -Infinity, hi = Infinity;
			for (let i = 0; i < 3; ++i) {
				const a = v[i] - (clip.bbox.max[i] + shift[i] + margin), b = v[i] - (clip.bbox.min[i] + shift[i] - margin);
				const u = clip.up[i];
				if (Math.abs(u) < 1e-9) {
					if (a > 0 || b < 0) lo = Infinity;
				} else {
					lo = Math.max(lo, Math.min(a / u, b / u));
					hi = Math.min(hi, Math.max(a / u, b / u));
				}
			}
			assert.ok(lo <= hi, `vertex ${v} is off every line along up ${clip.up} through the placed clip's box`);
		}
		await waitFrameCurrent();
		await shot('14-placed-on-another-animation');
		assert.deepEqual(pageErrors, [], 'no uncaught error in the page');
	});
});

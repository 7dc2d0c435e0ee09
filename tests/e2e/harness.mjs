// What the browser tests and the benchmark share: a real stsculpt-server on a free port with a
// temporary state dir, and Debian's chromium headless through playwright-core, every file either
// writes kept in one temporary folder.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { randomBytes } from 'node:crypto';
import { chromium } from 'playwright-core';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const serverBin = process.env.STSCULPT_SERVER_BIN ?? path.join(repoRoot, 'build/bin/stsculpt-server');
export const chromiumBin = process.env.STSCULPT_CHROMIUM ?? '/usr/bin/chromium';

// The flags that make WebGL 2 run on SwiftShader without a GPU or a display (shared/notes/dependencies.md).
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
	'--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'];

/** A temporary folder for everything the run writes; HOME, XDG dirs and TMPDIR point into it. */
export function scratch() {
	const dir = mkdtempSync(path.join(tmpdir(), 'stsculpt-e2e-'));
	for (const sub of ['home', 'config', 'cache', 'tmp', 'state', 'profile']) mkdirSync(path.join(dir, sub));
	const env = { ...process.env, HOME: path.join(dir, 'home'), XDG_CONFIG_HOME: path.join(dir, 'config'), XDG_CACHE_HOME: path.join(dir, 'cache'), TMPDIR: path.join(dir, 'tmp') };
	return { dir, env, remove: () => rmSync(dir, { recursive: true, force: true }) };
}

/**
 * Starts the server on port 0 and resolves once it listens (it prints the port it bound).
 * @returns {{url:string, token:string, stop:Function, api:Function}}
 */
export function startServer(work, { dataRoot = path.join(repoRoot, 'deploy/demo'), demo = true } = {}) {
	const token = randomBytes(16).toString('hex');
	const args = ['--host', '127.0.0.1', '--port', '0', '--data-root', dataRoot, '--state-dir', path.join(work.dir, 'state'),
		'--admin-token', token, '--web-root', path.join(repoRoot, 'web_client')];
	if (demo) args.push('--demo');
	const child = spawn(serverBin, args, { env: work.env, stdio: ['ignore', 'pipe', 'pipe'] });
	let log = '';
	return new Promise((resolve, reject) => {
		const onData = (chunk) => {
			log += chunk;
			const m = /listening on (http:\/\/[^/\s]+)\//.exec(log);
			if (m) {
				child.stderr.off('data', onData);
				child.stderr.on('data', () => {});
				const url = m[1];
				resolve({
					url,
					token,
					child,
					log: () => log,
					/** A request to the API as the admin; resolves to {status, body}. */
					async api(method, route, body) {
						const res = await fetch(`${url}/api/v1${route}`, {
							method,
							headers: { Authorization: `Bearer ${token}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
							body: body ? JSON.stringify(body) : undefined,
						});
						const text = await res.text();
						let parsed = text;
						try { parsed = JSON.parse(text); } catch { /* not JSON */ }
						return { status: res.status, body: parsed, headers: res.headers };
					},
					stop: () => new Promise((done) => {
						if (child.exitCode !== null) return done();
						child.once('exit', done);
						child.kill('SIGTERM');
					}),
				});
			}
		};
		child.stderr.setEncoding('utf8');
		child.stderr.on('data', onData);
		child.stdout.resume();
		child.once('exit', (code) => reject(new Error(`stsculpt-server exited with ${code} before listening:\n${log}`)));
		child.once('error', reject);
	});
}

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

// Browser editor benchmark (not part of CTest): in Debian's chromium headless (SwiftShader: no
// GPU), against a real server, on ../shared/data/splash-flip-64 (48 frames of about 50k vertices)
// with one paste so the frames are edited ones. Measures
//   1. Draco decode (worker, normals, colours) and upload + first draw per frame;
//   2. playback fps after the first pass (every frame cached), at 24 fps asked and uncapped;
//   3. time from opening the page to the first drawn frame.
// Usage: node tests/bench/web_client_bench.mjs [sequence]   (after tests/e2e/run.sh installed
// playwright-core). STSCULPT_SHARED_DATA overrides the data folder. Prints JSON; also writes
// tests/artifacts/bench/web_client_bench.json.

import path from 'node:path';
import { mkdirSync, writeFileSync } from 'node:fs';
import { repoRoot, scratch, startServer, launchBrowser } from '../e2e/harness.mjs';

const sequence = process.argv[2] ?? 'splash-flip-64';
const dataRoot = process.env.STSCULPT_SHARED_DATA ?? path.resolve(repoRoot, '../shared/data');
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
const mean = (xs) => xs.reduce((s, x) => s + x, 0) / xs.length;

async function waitJob(server, job) {
	for (;;) {
		const j = (await server.api('GET', `/jobs/${job}`)).body;
		if (j.state === 'done') return j;
		if (j.state !== 'queued' && j.state !== 'running') throw new Error(`job ${job} ${j.state}: ${j.error}`);
		await new Promise((r) => setTimeout(r, 200));
	}
}

const work = scratch();
const server = await startServer(work, { dataRoot, demo: false });
let browser;
try {
	// ---- the animation, a detection and one paste, through the API
	const created = await server.api('POST', '/animations', { source: sequence });
	if (created.status !== 202) throw new Error(`load ${sequence}: ${JSON.stringify(created.body)}`);
	await waitJob(server, created.body.job);
	const id = created.body.id;
	const detected = await server.api('PUT', `/animations/${id}/detection`, {});
	if (detected.status === 202) await waitJob(server, detected.body.job);
	const features = (await server.api('GET', `/animations/${id}/features`)).body;
	const biggest = features.reduce((a, f) => (f.frames.reduce((s, x) => s + x.vertices, 0) > a.frames.reduce((s, x) => s + x.vertices, 0) ? f : a));
	const clip = (await server.api('POST', '/clips', { animation: id, features: [biggest.id], mode: 'copy' })).body;
	const width = clip.bbox.max[0] - clip.bbox.min[0];
	const pasted = await server.api('POST', `/animations/${id}/pastes`, { clip: clip.id, position: [clip.anchor[0] + 0.75 * width, clip.anchor[1], clip.anchor[2]], start_frame: 0 });
	if (pasted.status !== 201) throw new Error(`paste: ${JSON.stringify(pasted.body)}`);
	const animation = (await server.api('GET', `/animations/${id}`)).body;

	browser = await launchBrowser(work);
	const { page } = browser;

	// ---- 3. opening the page to the first drawn frame (three runs, a fresh page load each)
	const firstDraw = [];
	for (let run = 0; run < 3; ++run) {
		await page.goto(`${server.url}/?token=${server.token}`);
		await page.waitForFunction(() => window.__stsculpt && window.__stsculpt.ready, null, { timeout: 180000 });
		firstDraw.push(await page.evaluate(() => window.__stsculpt.firstDrawMs));
	}

	// ---- 1. decode and upload, frame by frame (the bytes fetched first, outside the timing)
	const perFrame = await page.evaluate(async (frames) => {
		const h = window.__stsculpt;
		const out = [];
		for (const t of frames) {
			const res = await h.cache.request(t);
			const header = res.headers.get('X-Attributes') ?? '';
			const bytes = await res.arrayBuffer();
			const kbytes = bytes.byteLength / 1024; // before decoding detaches the buffer
			const start = performance.now();
			const geometry = await h.cache.decode(bytes, header);
			const decodeMs = performance.now() - start;
			const uploadMs = h.viewport.timeUpload(geometry);
			out.push({ t, vertices: geometry.getAttribute('position').count, kbytes, decodeMs, uploadMs, attributes: header !== '' });
			geometry.dispose();
		}
		return out;
	}, Array.from({ length: 12 }, (_, k) => Math.floor((k * animation.frames) / 12)));

	// ---- 2. playback after the first pass
	await page.evaluate(() => {
		const h = window.__stsculpt;
		h.editor.setPlaying(false);
		h.editor.loop = true;
		h.editor.fps = 24;
		h.editor.setFrame(0);
		h.editor.setPlaying(true);
	});
	await page.waitForFunction((n) => {
		const c = window.__stsculpt.cache;
		return [...c.entries.keys()].filter((t) => !c.stale.has(t)).length === n;
	}, animation.frames, { timeout: 300000 });
	const fetchedBefore = await page.evaluate(() => window.__stsculpt.cache.stats.fetched);
	const playback = {};
	for (const fps of [24, 1000]) {
		playback[fps === 24 ? 'asked24' : 'uncapped'] = await page.evaluate(async ({ fps, frames }) => {
			const h = window.__stsculpt;
			h.editor.fps = fps;
			const times = [];
			const off = h.editor.signals.frameDrawn.add(() => times.push(performance.now()));
			await new Promise((resolve) => {
				const check = () => (times.length >= 2 * frames + 1 ? resolve() : setTimeout(check, 50));
				check();
			});
			off();
			return { frames: times.length - 1, fps: ((times.length - 1) * 1000) / (times[times.length - 1] - times[0]) };
		}, { fps, frames: animation.frames });
	}
	const fetchedDuring = (await page.evaluate(() => window.__stsculpt.cache.stats.fetched)) - fetchedBefore;

	const big = perFrame.filter((f) => f.vertices >= 40000);
	const result = {
		sequence,
		frames: animation.frames,
		vertices: { min: Math.min(...animation.frame_info.map((f) => f.vertices)), max: Math.max(...animation.frame_info.map((f) => f.vertices)) },
		decodeMsPerFrame: { mean: mean(big.map((f) => f.decodeMs)), median: median(big.map((f) => f.decodeMs)) },
		uploadAndDrawMsPerFrame: { mean: mean(big.map((f) => f.uploadMs)), median: median(big.map((f) => f.uploadMs)) },
		playbackFpsAfterFirstPass: { asked24: playback.asked24.fps, uncapped: playback.uncapped.fps },
		framesFetchedDuringTimedPlayback: fetchedDuring,
		firstDrawMs: { runs: firstDraw, median: median(firstDraw) },
		perFrame,
	};
	const dir = path.join(repoRoot, 'tests/artifacts/bench');
	mkdirSync(dir, { recursive: true });
	writeFileSync(path.join(dir, 'web_client_bench.json'), JSON.stringify(result, null, 2));
	console.log(JSON.stringify(result, null, 2));
} finally {
	if (browser) await browser.context.close();
	await server.stop();
	work.remove();
}

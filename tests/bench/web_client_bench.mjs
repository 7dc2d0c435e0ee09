// Browser editor benchmark (not part of CTest): in Debian's chromium headless (SwiftShader: no
// GPU), against a real server, on ../shared/data/splash-flip-64 (48 frames of about 50k vertices)
// with one paste so the frames are edited ones. Measures
//   1. Draco decode (worker, normals, colours) and upload + first draw per frame;
//   2. playback fps after the first pass (every frame cached), at 24 fps asked and uncapped: as
//      the editor plays (on a software rasteriser its flipbook shows the images of the first
//      pass), and with every frame drawn live (flipbook off, as when the camera moves during
//      playback), with the time per frame split into our JS, the render call and the rest (the
//      rasteriser, in chromium's GPU process: its CPU time per frame is read from /proc);
//   3. time from opening the page to the first drawn frame, and what the page waited for;
//   4. the ceiling of this browser: an empty scene and one static mesh redrawn every frame.
// Usage: node tests/bench/web_client_bench.mjs [sequence]   (after tests/e2e/run.sh installed
// playwright-core). STSCULPT_SHARED_DATA overrides the data folder. Prints JSON; also writes
// tests/artifacts/bench/web_client_bench.json.

import path from 'node:path';
import { mkdirSync, writeFileSync, readFileSync, readdirSync } from 'node:fs';
import { loadavg } from 'node:os';
import { repoRoot, scratch, startServer, launchBrowser } from '../e2e/harness.mjs';

const sequence = process.argv[2] ?? 'splash-flip-64';
const dataRoot = process.env.STSCULPT_SHARED_DATA ?? path.resolve(repoRoot, '../shared/data');
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
const mean = (xs) => xs.reduce((s, x) => s + x, 0) / xs.length;
const load = () => loadavg().map((x) => Number(x.toFixed(2)));

/** CPU milliseconds used so far by chromium's GPU process (SwiftShader rasterises there), from /proc. */
function gpuProcessCpuMs(profileDir) {
	let ms = 0;
	for (const pid of readdirSync('/proc').filter((p) => /^\d+$/.test(p))) {
		try {
			const cmd = readFileSync(`/proc/${pid}/cmdline`, 'utf8');
			if (!cmd.includes('--type=gpu-process') || !cmd.includes(profileDir)) continue;
			const stat = readFileSync(`/proc/${pid}/stat`, 'utf8');
			const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
			ms += ((Number(fields[11]) + Number(fields[12])) * 1000) / 100; // utime + stime, in USER_HZ (100 on Linux)
		} catch {
			// the process ended meanwhile
		}
	}
	return ms;
}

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
	// The last load's requests (start and end since the navigation began) and the first draw.
	const firstDrawTimeline = await page.evaluate(() => {
		const round = (x) => Math.round(x);
		const requests = performance.getEntriesByType('resource').map((e) => ({
			name: e.name.replace(location.origin, '').replace(/\?.*$/, ''),
			start: round(e.startTime),
			end: round(e.responseEnd),
		}));
		const nav = performance.getEntriesByType('navigation')[0];
		return { documentEnd: round(nav.responseEnd), domContentLoaded: round(nav.domContentLoadedEventEnd), firstDraw: round(window.__stsculpt.firstDrawMs), requests };
	});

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

	// ---- 2. playback after the first pass (the first pass is the one that fills the cache),
	// once the page has finished opening the animation (its pastes and history arrive after the
	// first draw; the pastes redraw the overlays, which drops the flipbook's images)
	await page.waitForFunction(() => window.__stsculpt.editor.serverHistory !== null, null, { timeout: 60000 });
	const rendererName = await page.evaluate(() => window.__stsculpt.viewport.rendererName);
	await page.evaluate(() => {
		const h = window.__stsculpt;
		h.editor.setPlaying(false);
		h.editor.loop = true;
		h.editor.fps = 24;
		h.editor.setFrame(0);
		h.editor.setPlaying(true);
	});
	// The first pass is over once every frame is cached and has been drawn (the cache fills
	// faster than SwiftShader draws: the playhead is then still on its way).
	await page.waitForFunction((n) => {
		const { cache, drawn } = window.__stsculpt;
		return [...cache.entries.keys()].filter((t) => !cache.stale.has(t)).length === n && drawn.size === n;
	}, animation.frames, { timeout: 300000 });
	const fetchedBefore = await page.evaluate(() => window.__stsculpt.cache.stats.fetched);
	const profileDir = path.join(work.dir, 'profile');
	/** Two passes at `fps` with the flipbook on or off; per frame: fps, our JS, the render call, the rest. */
	async function timePlayback(fps, flipbook) {
		const loadBefore = load();
		const cpuBefore = gpuProcessCpuMs(profileDir);
		const r = await page.evaluate(async ({ fps, frames, flipbook }) => {
			const h = window.__stsculpt;
			const { viewport, editor } = h;
			viewport.useFlipbook(flipbook);
			editor.fps = fps;
			const images = viewport.images;
			const shownBefore = images ? images.stats.shown : 0;
			// Our JS per frame: the frameChanged listeners (cache plan, gizmo, timeline) and the
			// render call (three.js: the draw calls it queues; the rasterising runs elsewhere).
			// Wraps target[name] to record each call's duration; returns the durations and an undo.
			const timeCalls = (target, name) => {
				const original = target[name];
				const ms = [];
				target[name] = (...args) => {
					const a = performance.now();
					original.apply(target, args);
					ms.push(performance.now() - a);
				};
				return { ms, restore: () => (target[name] = original) };
			};
			const dispatchTimes = timeCalls(editor.signals.frameChanged, 'dispatch');
			const renderTimes = timeCalls(viewport.renderer, 'render');
			const jsMs = dispatchTimes.ms;
			const renderMs = renderTimes.ms;
			const times = [];
			const off = editor.signals.frameDrawn.add(() => times.push(performance.now()));
			await new Promise((resolve) => {
				const check = () => (times.length >= 2 * frames + 1 ? resolve() : setTimeout(check, 50));
				check();
			});
			off();
			dispatchTimes.restore();
			renderTimes.restore();
			const n = times.length - 1;
			const msPerFrame = (times[n] - times[0]) / n;
			const perFrame = (xs) => xs.reduce((s, x) => s + x, 0) / n;
			return {
				frames: n,
				fps: 1000 / msPerFrame,
				msPerFrame,
				jsMsPerFrame: perFrame(jsMs),
				renderCallMsPerFrame: perFrame(renderMs),
				liveRenders: renderMs.length,
				flipbookShown: images ? images.stats.shown - shownBefore : 0,
			};
		}, { fps, frames: animation.frames, flipbook });
		r.otherMsPerFrame = r.msPerFrame - r.jsMsPerFrame - r.renderCallMsPerFrame;
		r.gpuProcessCpuMsPerFrame = (gpuProcessCpuMs(profileDir) - cpuBefore) / r.frames;
		r.load = [loadBefore, load()];
		return r;
	}
	const playback = { asked24: await timePlayback(24, true), uncapped: await timePlayback(1000, true) };
	const live = { asked24: await timePlayback(24, false), uncapped: await timePlayback(1000, false) };
	await page.evaluate(() => {
		const h = window.__stsculpt;
		h.editor.setPlaying(false);
		h.viewport.useFlipbook(true);
	});
	const fetchedDuring = (await page.evaluate(() => window.__stsculpt.cache.stats.fetched)) - fetchedBefore;

	// ---- 4. the ceiling: requestAnimationFrame loops drawing an empty scene, then one cached
	// frame's mesh over and over (no geometry changes), in the viewport's renderer and canvas
	const ceiling = {};
	for (const what of ['emptyScene', 'staticMesh']) {
		const cpuBefore = gpuProcessCpuMs(profileDir);
		const loadBefore = load();
		ceiling[what] = await page.evaluate(async (what) => {
			const THREE = await import('three');
			const { viewport, cache, editor } = window.__stsculpt;
			const scene = what === 'emptyScene' ? new THREE.Scene() : viewport.scene;
			viewport.mesh.geometry = cache.geometry(editor.frame);
			viewport.mesh.visible = true;
			const frames = 48;
			const stamps = [];
			await new Promise((resolve) => {
				const step = (now) => {
					viewport.renderer.render(scene, viewport.camera);
					stamps.push(now);
					if (stamps.length < frames + 1) requestAnimationFrame(step);
					else resolve();
				};
				requestAnimationFrame(step);
			});
			return { frames, fps: (frames * 1000) / (stamps[frames] - stamps[0]) };
		}, what);
		ceiling[what].gpuProcessCpuMsPerFrame = (gpuProcessCpuMs(profileDir) - cpuBefore) / ceiling[what].frames;
		ceiling[what].load = [loadBefore, load()];
	}

	const big = perFrame.filter((f) => f.vertices >= 40000);
	const result = {
		sequence,
		frames: animation.frames,
		vertices: { min: Math.min(...animation.frame_info.map((f) => f.vertices)), max: Math.max(...animation.frame_info.map((f) => f.vertices)) },
		decodeMsPerFrame: { mean: mean(big.map((f) => f.decodeMs)), median: median(big.map((f) => f.decodeMs)) },
		uploadAndDrawMsPerFrame: { mean: mean(big.map((f) => f.uploadMs)), median: median(big.map((f) => f.uploadMs)) },
		renderer: rendererName,
		playbackFpsAfterFirstPass: { asked24: playback.asked24.fps, uncapped: playback.uncapped.fps },
		playbackFpsEveryFrameDrawn: { asked24: live.asked24.fps, uncapped: live.uncapped.fps },
		ceilingFps: { emptyScene: ceiling.emptyScene.fps, staticMesh: ceiling.staticMesh.fps },
		playback,
		live,
		ceiling,
		framesFetchedDuringTimedPlayback: fetchedDuring,
		firstDrawMs: { runs: firstDraw, median: median(firstDraw) },
		firstDrawTimeline,
		loadAverage: load(),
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

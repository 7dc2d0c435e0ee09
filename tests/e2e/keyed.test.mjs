// The client's keyframe evaluation (web_client/js/core/curves.js through trajectory.js) against
// the server's: a paste with smooth position and scale keys and a slerped rotation is rendered by
// the server at a target frame between keys; the same paste with those keys replaced by the
// constants the client evaluates there must render the same vertices. Wrong evaluations (linear
// instead of smooth, the clip time rounded to a frame) must not, so the comparison can tell.
// No browser: the client's pure modules run here in node against a real server.

import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { scratch, startServer } from './harness.mjs';
import { keyedValue, shownClipTime } from '../../web_client/js/core/trajectory.js';

const READY_MS = 120000;

describe('keyframes: the client evaluates them where the server renders them', { timeout: 300000 }, () => {
	let work, server, animation;

	/** Polls until the check returns something truthy (the server loads and detects in jobs). */
	async function until(what, check) {
		const deadline = Date.now() + READY_MS;
		for (;;) {
			const value = await check();
			if (value) return value;
			if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}`);
			await new Promise((r) => setTimeout(r, 100));
		}
	}

	/** The vertex positions of the edited frame t, as the server sends it in OBJ. */
	async function vertices(t) {
		const res = await fetch(`${server.url}/api/v1/animations/${animation}/frames/${t}?format=obj`, { headers: { Authorization: `Bearer ${server.token}` } });
		assert.equal(res.status, 200);
		return (await res.text()).split('\n').filter((l) => l.startsWith('v ')).map((l) => l.slice(2).trim().split(/\s+/).map(Number));
	}

	/** The largest distance between corresponding vertices (Infinity when the counts differ). */
	function maxDistance(a, b) {
		if (a.length !== b.length) return Infinity;
		return a.reduce((m, v, i) => Math.max(m, Math.hypot(v[0] - b[i][0], v[1] - b[i][1], v[2] - b[i][2])), 0);
	}

	before(async () => {
		work = scratch();
		server = await startServer(work);
		animation = (await server.api('GET', '/animations')).body[0].id;
		await until('the demo to load', async () => (await server.api('GET', `/animations/${animation}`)).body.state === 'ready');
		const detected = await server.api('PUT', `/animations/${animation}/detection`, { beta: 10, gamma: 25, lambda: 1, threshold: 'signed', morphology: [{ op: 'close', order: 4 }] });
		if (detected.body.job) await until('the detection', async () => (await server.api('GET', `/jobs/${detected.body.job}`)).body.state === 'done');
	});

	after(async () => {
		if (server) await server.stop();
		if (work) work.remove();
	});

	it('smooth position and scale keys and slerped rotation keys, at a clip time between keys', async () => {
		// A droplet (closed when it appears) that lasts: its vertices are placed by the paste's transform.
		const features = (await server.api('GET', `/animations/${animation}/features`)).body;
		const drop = features.filter((f) => f.frames[0].closed).sort((a, b) => b.end - b.start - (a.end - a.start))[0];
		assert.ok(drop && drop.end - drop.start >= 8, `the demo has a closed feature lasting 8 frames or more: ${JSON.stringify(features.map((f) => [f.start, f.end]))}`);
		const clip = await server.api('POST', '/clips', { animation, features: [drop.id], mode: 'copy' });
		assert.equal(clip.status, 201);
		const frames = clip.body.frames;
		const a = clip.body.anchor;
		const at = (dx, dy, dz) => [a[0] + dx, a[1] + dy, a[2] + dz];
		const turn = (angle) => [Math.cos(angle / 2), 0, 0, Math.sin(angle / 2)]; // about z
		const keys = {
			position: { interpolation: 'smooth', keys: [[0, at(0.3, 0, 0)], [2, at(0.5, 0.1, 0)], [5, at(0.3, 0.35, 0.1)]] },
			rotation: { interpolation: 'linear', keys: [[0, turn(0)], [6, turn(Math.PI / 2)]] },
			scale: { interpolation: 'smooth', keys: [[1, [1, 1, 1]], [4, [1.6, 1.4, 1.2]], [6, [0.8, 0.8, 0.8]]] },
		};
		const created = await server.api('POST', `/animations/${animation}/pastes`, { clip: clip.body.id, start_frame: 2, time_scale: 0.5, keys });
		assert.equal(created.status, 201);
		const pid = created.body.id;
		const paste = (await server.api('GET', `/animations/${animation}/pastes`)).body.find((p) => p.id === pid);

		// Target frame 9 shows clip time (9 - 2) * 0.5 = 3.5: between keys on every channel.
		const frame = 9;
		const time = shownClipTime(paste, frame, frames);
		assert.equal(time, 3.5);
		const keyed = await vertices(frame);

		const noKeys = { position: { keys: [] }, rotation: { keys: [] }, scale: { keys: [] } };
		const constantsAt = async (p, t) => {
			const res = await server.api('PATCH', `/animations/${animation}/pastes/${pid}`, {
				position: keyedValue(p, 'position', t), rotation: keyedValue(p, 'rotation', t), scale: keyedValue(p, 'scale', t), keys: noKeys,
			});
			assert.equal(res.status, 200, JSON.stringify(res.body));
			return vertices(frame);
		};
		const client = await constantsAt(paste, time);
		const error = maxDistance(keyed, client);
		// OBJ prints 7 significant digits and the server works in single precision.
		assert.ok(error < 1e-5, `the server renders the keyed paste where the client's values put it: max vertex distance ${error}`);

		const linear = { ...paste, keys: Object.fromEntries(Object.entries(paste.keys).map(([c, k]) => [c, { ...k, interpolation: 'linear' }])) };
		const asLinear = maxDistance(keyed, await constantsAt(linear, time));
		assert.ok(asLinear > 1e-3, `evaluated linearly the paste would sit elsewhere (by ${asLinear})`);
		const asRounded = maxDistance(keyed, await constantsAt(paste, Math.round(time)));
		assert.ok(asRounded > 1e-3, `at the clip time rounded to a frame it would too (by ${asRounded})`);
	});
});

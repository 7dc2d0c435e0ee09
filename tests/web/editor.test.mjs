// The Editor, its commands and the Api against a fake server: what each action sends, and that
// undo and redo go to the server's /undo and /redo.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Api, ApiError } from '../../web_client/js/core/Api.js';
import { Editor, DEFAULT_DETECTION } from '../../web_client/js/core/Editor.js';
import { Signal } from '../../web_client/js/core/Signals.js';

/** A fetch that records requests and answers from a table of handlers. */
function fakeServer(routes) {
	const calls = [];
	const fetch = async (url, init) => {
		const u = new URL(url, 'http://x');
		const key = `${init.method} ${u.pathname.replace('/api/v1', '')}`;
		calls.push({ key, body: init.body ? JSON.parse(init.body) : undefined, headers: init.headers, query: u.searchParams });
		const handler = routes[key];
		if (!handler) return response(404, { type: 'about:blank', title: 'Not Found', status: 404, detail: `no route ${key}` });
		const [status, body] = handler(calls[calls.length - 1]);
		return response(status, body);
	};
	return { fetch, calls };
}

function response(status, body) {
	return { ok: status >= 200 && status < 300, status, json: async () => body, headers: new Map() };
}

test('the api sends the bearer token and turns a problem into an ApiError in words', async () => {
	const server = fakeServer({ 'POST /animations/a1/undo': () => [409, { type: 'about:blank', title: 'Conflict', status: 409, detail: 'nothing to undo' }] });
	const api = new Api({ token: 'T', fetch: server.fetch });
	await assert.rejects(api.undo('a1'), (e) => e instanceof ApiError && e.status === 409 && e.message === 'Could not undo: not possible right now (nothing to undo).');
	assert.equal(server.calls[0].headers.Authorization, 'Bearer T');
	assert.equal(api.authedUrl('/jobs/j1/events'), '/api/v1/jobs/j1/events?token=T');
	const down = new Api({ token: 'T', fetch: async () => { throw new TypeError('Failed to fetch'); } });
	await assert.rejects(down.me(), /Could not sign in: the server cannot be reached/);
});

function editorWithPastes() {
	let revision = 3;
	let pastes = [];
	const routes = {
		'GET /animations/a1/pastes': () => [200, pastes],
		'GET /animations/a1/history': () => [200, { revision, position: 0, entries: [] }],
		'GET /clips/c1': () => [200, { id: 'c1', frames: 4 }],
		'POST /animations/a1/pastes': (c) => {
			pastes = [{ id: 'p1', ...c.body }];
			return [201, { id: 'p1', revision: ++revision, frames: [5, 6] }];
		},
		'PATCH /animations/a1/pastes/p1': (c) => {
			pastes = [{ ...pastes[0], ...c.body }];
			return [200, { id: 'p1', revision: ++revision, frames: [5, 6] }];
		},
		'DELETE /animations/a1/pastes/p1': () => {
			pastes = [];
			return [200, { id: 'p1', revision: ++revision, frames: [5, 6] }];
		},
		'POST /animations/a1/undo': () => [200, { revision: ++revision, frames: [5, 6] }],
		'POST /animations/a1/redo': () => [200, { revision: ++revision, frames: [5, 6] }],
	};
	const server = fakeServer(routes);
	const editor = new Editor(new Api({ token: 'T', fetch: server.fetch }));
	editor.animationId = 'a1';
	editor.animation = { frames: 30 };
	editor.revision = 3;
	editor.clip = { id: 'c1', frames: 4, anchor: [0, 0, 0], bbox: { min: [-0.1, 0, 0], max: [0.1, 0, 0] } };
	return { editor, server };
}

test('paste, move, undo, redo: each a command; undo and redo call the server', async () => {
	const { editor, server } = editorWithPastes();
	const changes = [];
	editor.signals.revisionChanged.add((c) => changes.push(c));
	editor.frame = 5;
	await editor.paste();
	const post = server.calls.find((c) => c.key === 'POST /animations/a1/pastes');
	assert.equal(post.body.clip, 'c1');
	assert.equal(post.body.start_frame, 5, 'pasted at the playhead');
	assert.ok(post.body.position[0] > 0.1, 'shifted off its source');
	assert.equal(editor.selectedPaste, 'p1');

	await editor.setPaste('p1', { position: [1, 2, 3] });
	assert.deepEqual(editor.pastes[0].position, [1, 2, 3]);
	assert.equal(editor.lastCommand.name, 'change paste p1 (position)');

	await editor.undo();
	assert.ok(server.calls.some((c) => c.key === 'POST /animations/a1/undo'));
	await editor.redo();
	assert.ok(server.calls.some((c) => c.key === 'POST /animations/a1/redo'));
	assert.deepEqual(changes.map((c) => c.revision), [4, 5, 6, 7], 'every change announced once, in order');
	assert.deepEqual(changes[0].frames, [5, 6]);
});

test('undo and redo are named after the server\'s history, whichever session made the change', async () => {
	const { editor, server } = editorWithPastes();
	// This session pasted (r4); another session moved the paste since (r5). Undo undoes the move.
	const entries = [{ description: 'paste crown (c1) at frame 5', revision: 4 }, { description: 'edit paste p1', revision: 5 }];
	let position = 2;
	const routes = {
		'GET /animations/a1/history': () => [200, { revision: 5, position, entries }],
		'POST /animations/a1/undo': () => [200, { revision: 6, frames: [5] }],
		'POST /animations/a1/redo': () => [200, { revision: 7, frames: [5] }],
	};
	const fetch = server.fetch;
	editor.api = new Api({ token: 'T', fetch: async (url, init) => {
		const key = `${init.method} ${new URL(url, 'http://x').pathname.replace('/api/v1', '')}`;
		if (key === 'POST /animations/a1/undo') position = 1;
		if (key === 'POST /animations/a1/redo') position = 2;
		if (routes[key]) return response(...routes[key]());
		return fetch(url, init);
	} });
	editor.revision = 5;
	const described = [];
	editor.signals.revisionChanged.add((c) => described.push(c.description));
	await editor.undo();
	await editor.redo();
	assert.deepEqual(described, ['undo edit paste p1', 'redo edit paste p1']);
});

test('undo with no command of this session still undoes the server\'s last change', async () => {
	const { editor, server } = editorWithPastes();
	await editor.undo();
	assert.equal(server.calls.filter((c) => c.key === 'POST /animations/a1/undo').length, 1);
	assert.equal(editor.revision, 4);
});

test('a paste pressed while the copy is in flight waits for it and pastes the new clip', async () => {
	const { editor, server } = editorWithPastes();
	let answerCopy;
	const fetch = server.fetch;
	editor.api = new Api({ token: 'T', fetch: async (url, init) => {
		if (init.method === 'POST' && url.endsWith('/clips')) {
			await new Promise((r) => (answerCopy = r));
			return response(201, { id: 'c2', frames: 8, anchor: [1, 0, 0], bbox: { min: [0.9, 0, 0], max: [1.1, 0, 0] } });
		}
		return fetch(url, init);
	} });
	editor.selection = [3];
	const copied = editor.copy();
	const pasted = editor.paste();
	await new Promise((r) => setTimeout(r, 10));
	assert.equal(server.calls.filter((c) => c.key === 'POST /animations/a1/pastes').length, 0, 'no paste before the copy answers');
	answerCopy();
	await Promise.all([copied, pasted]);
	const post = server.calls.find((c) => c.key === 'POST /animations/a1/pastes');
	assert.equal(post.body.clip, 'c2', 'the clip just copied, not the one before it');
	assert.equal(editor.clipInFlight, null);
});

test('overlapping detections apply only the newest result', async () => {
	let resolveFirst;
	const routes = {
		'PUT /animations/a1/detection': (c) => [200, { features: c.body.gamma === 1 ? 10 : 3, revision: c.body.gamma === 1 ? 5 : 6 }],
		'GET /animations/a1/features': () => [200, [{ id: 7, start: 0, end: 1, frames: [] }]],
	};
	const server = fakeServer(routes);
	const slow = async (url, init) => {
		if (init.method === 'PUT' && JSON.parse(init.body).gamma === 1) await new Promise((r) => (resolveFirst = r));
		return server.fetch(url, init);
	};
	const editor = new Editor(new Api({ token: 'T', fetch: slow }));
	editor.animationId = 'a1';
	const first = editor.setDetection({ gamma: 1 });
	const second = editor.setDetection({ gamma: 2 });
	await second;
	resolveFirst();
	await first;
	assert.equal(editor.revision, 6);
	assert.equal(editor.detection.gamma, 2);
	assert.equal(server.calls.filter((c) => c.key === 'GET /animations/a1/features').length, 1, 'the stale result is dropped');
});

test('a detection is sent with the playhead, and the frames the server has first are shown before the job ends', async () => {
	const routes = {
		'PUT /animations/a1/detection': () => [202, { job: 'j1', ready_frames: [2, 3, 4] }],
		'GET /animations/a1/features': () => [200, []],
	};
	const server = fakeServer(routes);
	const editor = new Editor(new Api({ token: 'T', fetch: server.fetch }));
	editor.animationId = 'a1';
	editor.frame = 3;
	const order = [];
	editor.signals.detectionPreviewed.add((frames) => order.push(['previewed', frames]));
	editor.api.followJob = async (id, onProgress) => {
		order.push(['following', id]);
		onProgress({ id, state: 'running', progress: 0.5, ready_frames: [2, 3, 4] });
		return { id, state: 'done', result: { features: 0, revision: 9 } };
	};
	await editor.setDetection({ gamma: 30 });
	const put = server.calls.find((c) => c.key === 'PUT /animations/a1/detection');
	assert.equal(put.query.get('playhead'), '3');
	assert.deepEqual(order, [['previewed', [2, 3, 4]], ['following', 'j1']], 'previewed once, before the job is followed');
	assert.equal(editor.revision, 9);
});

test('the colour range comes from GET .../detection, then from each detection result; it never goes back as a parameter', async () => {
	const first = { signed: [-12, 30], magnitude: [0.2, 31], samples: 100 };
	const second = { signed: [-8, 20], magnitude: [0.1, 21], samples: 100 };
	const routes = {
		'GET /animations/a1': () => [200, { id: 'a1', frames: 4, revision: 2 }],
		'GET /animations/a1/detection': () => [200, { ...DEFAULT_DETECTION, detected: true, color_range: first }],
		'GET /animations/a1/features': () => [200, []],
		'GET /animations/a1/pastes': () => [200, []],
		'GET /animations/a1/history': () => [200, { revision: 2, position: 0, entries: [] }],
		'PUT /animations/a1/detection': () => [200, { features: 0, revision: 3, color_range: second }],
	};
	const server = fakeServer(routes);
	const editor = new Editor(new Api({ token: 'T', fetch: server.fetch }));
	const legends = [];
	editor.signals.detectionChanged.add(() => legends.push(editor.colorRange));
	await editor.openAnimation('a1');
	assert.deepEqual(editor.colorRange, first);
	assert.equal(editor.detection.color_range, undefined, 'not a parameter');
	await editor.setDetection({ beta: 20 });
	assert.deepEqual(editor.colorRange, second);
	assert.deepEqual(legends.at(-1), second, 'the panels hear of the new range');
	const put = server.calls.find((c) => c.key === 'PUT /animations/a1/detection');
	assert.deepEqual(Object.keys(put.body).sort(), ['beta', 'gamma', 'lambda', 'morphology', 'threshold']);
});

test('selection: click selects, shift-click groups and ungroups', () => {
	const editor = new Editor(new Api({ token: 'T', fetch: async () => response(200, {}) }));
	editor.select(4);
	editor.select(9, true);
	assert.deepEqual(editor.selection, [4, 9]);
	editor.select(4, true);
	assert.deepEqual(editor.selection, [9]);
	editor.select(null);
	assert.deepEqual(editor.selection, []);
});

test('a signal listener that throws does not stop the others', () => {
	const s = new Signal();
	const seen = [];
	const original = console.error;
	console.error = () => {};
	s.add(() => { throw new Error('boom'); });
	const remove = s.add((v) => seen.push(v));
	s.dispatch(1);
	remove();
	s.dispatch(2);
	console.error = original;
	assert.deepEqual(seen, [1]);
});

test('an undo the server refuses is an error in words and changes nothing', async () => {
	const server = fakeServer({
		'GET /animations/a1/history': () => [200, { revision: 3, position: 0, entries: [] }],
		'POST /animations/a1/undo': () => [409, { type: 'about:blank', title: 'Conflict', status: 409, detail: 'nothing to undo' }],
	});
	const editor = new Editor(new Api({ token: 'T', fetch: server.fetch }));
	editor.animationId = 'a1';
	editor.revision = 3;
	const changes = [];
	editor.signals.revisionChanged.add((c) => changes.push(c));
	await assert.rejects(editor.undo(), /Could not undo: not possible right now \(nothing to undo\)/);
	assert.deepEqual([editor.revision, changes.length], [3, 0]);
});

test('keys: set with an interpolation, delete with the delete shortcut when one is selected, else the paste goes', async () => {
	const { editor, server } = editorWithPastes();
	await editor.paste();
	const patches = () => server.calls.filter((c) => c.key === 'PATCH /animations/a1/pastes/p1').map((c) => c.body);
	await editor.setKey('p1', 'rotation', 0, [1, 0, 0, 0], 'smooth');
	await editor.setKey('p1', 'rotation', 2, [0, 0, 0, 1]);
	await editor.setKey('p1', 'weight', 1, 0.5, 'linear');
	assert.deepEqual(patches()[1].keys, { rotation: { interpolation: 'smooth', keys: [[0, [1, 0, 0, 0]], [2, [0, 0, 0, 1]]] } },
		'a second key keeps the curve\'s interpolation');
	assert.deepEqual(patches()[2].keys.weight, { interpolation: 'linear', keys: [[1, 0.5]] });
	assert.ok(patches()[2].keys.rotation, 'every channel is sent, so the others stay');

	await editor.setInterpolation('p1', 'rotation', 'linear');
	assert.equal(patches()[3].keys.rotation.interpolation, 'linear');
	assert.deepEqual(patches()[3].keys.rotation.keys.length, 2);

	const selections = [];
	editor.signals.keySelected.add((k) => selections.push(k));
	editor.selectKey({ pasteId: 'p1', channel: 'rotation', t: 2 });
	await editor.deleteSelected();
	assert.deepEqual(patches()[4].keys.rotation, { interpolation: 'linear', keys: [[0, [1, 0, 0, 0]]] });
	assert.equal(editor.selectedKey, null, 'the deleted key is no longer selected');
	assert.deepEqual(selections.at(-1), null);
	assert.equal(editor.lastCommand.name, 'change paste p1 (keys)', 'one command, one PATCH of the keys');
	await assert.rejects(editor.deleteKey('p1', 'rotation', 2), /no rotation key at clip time 2/);

	await editor.deleteSelected();
	assert.ok(server.calls.some((c) => c.key === 'DELETE /animations/a1/pastes/p1'), 'no key selected: delete removes the paste');
});

test('a library item\'s tags and visibility are PATCHed', async () => {
	const server = fakeServer({ 'PATCH /library/l1': (c) => [200, { id: 'l1', ...c.body }] });
	const api = new Api({ token: 'T', fetch: server.fetch });
	const item = await api.updateLibraryItem('l1', { tags: ['a'], visibility: 'shared' });
	assert.deepEqual(server.calls[0].body, { tags: ['a'], visibility: 'shared' });
	assert.equal(item.visibility, 'shared');
});

// Boots the editor: the token (from ?token=, this tab's storage, or a form), the Api, the Editor
// state, the panels, the keyboard, and the live updates of the open animation (SSE).
//
// Test hook: `window.__stsculpt` = {editor, cache, viewport, animations, drawn, ready, firstDrawMs}. `drawn` is
// the set of frames the viewport has rendered with their geometry; `ready` becomes true once the
// first frame of the opened animation is drawn, `firstDrawMs` then holds the time since the
// navigation started. tests/e2e and tests/bench read it; nothing else does.

import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { Api } from './core/Api.js';
import { Editor } from './core/Editor.js';
import { actionFor } from './core/keymap.js';
import { FrameCache } from './FrameCache.js';
import { Viewport } from './panels/Viewport.js';
import { Timeline } from './panels/Timeline.js';
import { DetectionPanel } from './panels/DetectionPanel.js';
import { FeatureList } from './panels/FeatureList.js';
import { PastePanel } from './panels/PastePanel.js';
import { LibraryPanel } from './panels/LibraryPanel.js';
import { AnimationPanel } from './panels/AnimationPanel.js';
import { HelpOverlay } from './panels/HelpOverlay.js';
import { StatusBar } from './panels/StatusBar.js';
import { el, button } from './panels/ui.js';

const TOKEN_KEY = 'stsculpt-token';

function takeToken() {
	const url = new URL(location.href);
	const fromUrl = url.searchParams.get('token');
	if (fromUrl) {
		sessionStorage.setItem(TOKEN_KEY, fromUrl);
		// The token stays out of the address bar (and so out of bookmarks and screenshots).
		url.searchParams.delete('token');
		history.replaceState(null, '', url.pathname + url.search + url.hash);
		return fromUrl;
	}
	return sessionStorage.getItem(TOKEN_KEY) ?? '';
}

function askToken(message) {
	return new Promise((resolve) => {
		const input = el('input', { type: 'password', id: 'token-input', placeholder: 'token', autocomplete: 'off' });
		const form = el('form', { class: 'overlay', id: 'token-form' }, [el('div', { class: 'overlay-box' }, [
			el('h2', { text: 'stsculpt' }),
			el('p', { text: message }),
			input,
			el('button', { type: 'submit', text: 'open' }),
		])]);
		form.addEventListener('submit', (e) => {
			e.preventDefault();
			form.remove();
			sessionStorage.setItem(TOKEN_KEY, input.value.trim());
			resolve(input.value.trim());
		});
		document.body.append(form);
		input.focus();
	});
}

async function signIn() {
	let token = takeToken();
	let message = 'Enter your token (the server prints a URL with one at its first start).';
	for (;;) {
		if (!token) token = await askToken(message);
		const api = new Api({ token });
		try {
			const me = await api.me();
			return { api, me };
		} catch (error) {
			message = error.message;
			token = '';
		}
	}
}

async function main() {
	const { api, me } = await signIn();
	const editor = new Editor(api);
	const tools = { paint: false, paintMode: 'add', paintRadius: 0.03, gizmoMode: 'translate', trajectory: false };

	const draco = new DRACOLoader();
	draco.setDecoderPath(new URL('../node_modules/three/examples/jsm/libs/draco/', import.meta.url).href);
	draco.setWorkerLimit(2);
	draco.preload();

	const cache = new FrameCache(editor, draco);
	const viewport = Viewport(editor, cache, tools);
	const timeline = Timeline(editor, cache);
	const help = HelpOverlay();
	const status = StatusBar(editor);
	let events = null;

	async function open(id) {
		if (events) events.close();
		await editor.attempt(async () => {
			await waitUntilReady(api, id);
			await editor.openAnimation(id);
			events = api.events(`/animations/${id}/events`);
			events.addEventListener('revision', (e) => editor.remoteChange(JSON.parse(e.data)));
		});
	}
	const animations = AnimationPanel(editor, open);

	const side = el('aside', { id: 'side' }, [
		el('div', { class: 'who', text: `signed in as ${me.user}` }, [button('?', () => help.toggle(), { id: 'help-button', title: 'keyboard shortcuts' })]),
		animations.dom,
		DetectionPanel(editor, tools).dom,
		FeatureList(editor).dom,
		PastePanel(editor, tools, viewport).dom,
		LibraryPanel(editor, me.user).dom,
	]);
	const mainArea = el('main', {}, [viewport.dom, timeline.dom, status.dom]);
	document.getElementById('app').replaceChildren(mainArea, side, help.dom);

	const hook = { editor, cache, viewport, animations, drawn: new Set(), ready: false, firstDrawMs: null };
	window.__stsculpt = hook;
	editor.signals.frameDrawn.add((t) => {
		hook.drawn.add(t);
		if (!hook.ready) {
			hook.ready = true;
			hook.firstDrawMs = performance.now(); // since the navigation started
		}
	});

	const actions = {
		togglePlay: () => editor.setPlaying(!editor.playing),
		stepBack: () => editor.step(-1),
		stepForward: () => editor.step(1),
		firstFrame: () => editor.setFrame(0),
		lastFrame: () => editor.setFrame(editor.frames - 1),
		undo: () => editor.attempt(() => editor.undo()),
		redo: () => editor.attempt(() => editor.redo()),
		copy: () => editor.attempt(() => editor.copy()),
		cut: () => editor.attempt(() => editor.cut()),
		paste: () => editor.attempt(() => editor.paste()),
		delete: () => editor.attempt(() => editor.deleteSelected()),
		gizmoTranslate: () => ((tools.gizmoMode = 'translate'), viewport.placeGizmo()),
		gizmoRotate: () => ((tools.gizmoMode = 'rotate'), viewport.placeGizmo()),
		gizmoScale: () => ((tools.gizmoMode = 'scale'), viewport.placeGizmo()),
		frameAll: () => viewport.frameAll(),
		deselect: () => (editor.cancelPlacement(), editor.select(null), editor.selectPaste(null)),
		help: () => help.toggle(),
	};
	document.addEventListener('keydown', (e) => {
		if (e.target.closest && e.target.closest('input, select, textarea')) return;
		const action = actionFor(e);
		if (!action) return;
		e.preventDefault();
		actions[action]();
	});

	const list = await editor.attempt(() => animations.refresh());
	if (list && list.length > 0) {
		// The most recently loaded: the last one in the server's list.
		await open(list[list.length - 1].id);
	} else {
		editor.signals.status.dispatch('No animation yet: load one from the data root with the form on the right.');
	}
}

/** Waits while an animation is still loading (the demo loads as the server starts). */
async function waitUntilReady(api, id) {
	for (;;) {
		const a = await api.getAnimation(id);
		if (a.state === undefined || a.state === 'ready') return;
		if (a.state === 'failed') throw new Error(`The animation '${a.name}' failed to load (${a.error ?? 'no reason given'}).`);
		await new Promise((r) => setTimeout(r, 300));
	}
}

main();

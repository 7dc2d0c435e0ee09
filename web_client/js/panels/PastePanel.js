// The clipboard and the pastes: copy, cut, paste, the feature file in and out; the selected
// paste's gizmo mode, start frame, time scale, fades, trajectory and keyframes; undo and redo.

import { el, panel, button, numberField } from './ui.js';
import { clipTimeAt, setKey } from '../core/trajectory.js';
import { pasteRange } from '../core/timeline.js';

export function PastePanel(editor, tools, viewport) {
	const clipInfo = el('div', { class: 'clip-info', id: 'clip-info', text: 'No clip: select a feature and copy it.' });
	const fileInput = el('input', { type: 'file', accept: '.stsclip,application/octet-stream', hidden: true, id: 'import-file' });
	fileInput.addEventListener('change', () => {
		const file = fileInput.files[0];
		if (!file) return;
		editor.attempt(async () => {
			const clip = await editor.api.importClip(await file.arrayBuffer());
			editor.setClip(clip);
			editor.signals.status.dispatch(`Imported feature file ${file.name}.`);
		});
		fileInput.value = '';
	});
	const exportLink = el('a', { id: 'clip-file', text: 'export feature file', hidden: true });

	const list = el('ul', { class: 'pastes', id: 'paste-list' });
	const fields = el('div', { class: 'paste-fields', id: 'paste-fields', hidden: true });
	const startFrame = numberField('start frame', { value: 0, step: 1, id: 'start-frame' }, (v) => change({ start_frame: v }));
	const timeScale = numberField('time scale', { value: 1, step: 0.1, min: 0.05, id: 'time-scale' }, (v) => change({ time_scale: v }));
	const fadeIn = numberField('fade in', { value: 0, step: 1, min: 0, id: 'fade-in' }, (v) => change({ fade_in: v }));
	const fadeOut = numberField('fade out', { value: 0, step: 1, min: 0, id: 'fade-out' }, (v) => change({ fade_out: v }));
	const modeButtons = ['translate', 'rotate', 'scale'].map((m) => button(m, () => setGizmoMode(m), { id: `gizmo-${m}` }));
	const trajectoryToggle = el('input', { type: 'checkbox', id: 'edit-trajectory', onchange: () => {
		tools.trajectory = trajectoryToggle.checked;
		viewport.placeGizmo();
	} });
	const keys = el('div', { class: 'keys', id: 'keys' });
	fields.append(
		el('div', { class: 'row' }, modeButtons),
		startFrame, timeScale, fadeIn, fadeOut,
		el('label', { class: 'row' }, [trajectoryToggle, el('span', { text: 'edit the trajectory (drag the path point at the playhead)' })]),
		el('div', { class: 'row' }, [button('key position here', () => keyHere('position')), button('key scale here', () => keyHere('scale'))]),
		keys,
		button('remove paste', () => removeSelected(), { id: 'remove-paste' }),
	);

	const historyList = el('ol', { class: 'history', id: 'history' });

	function selected() {
		return editor.pastes.find((p) => p.id === editor.selectedPaste) ?? null;
	}
	function change(f) {
		const p = selected();
		if (p) editor.attempt(() => editor.setPaste(p.id, f));
	}
	function setGizmoMode(m) {
		tools.gizmoMode = m;
		viewport.placeGizmo();
	}
	function keyHere(which) {
		const p = selected();
		if (!p) return;
		const k = Math.max(0, clipTimeAt(p, editor.frame));
		const value = which === 'position' ? p.position : Array.isArray(p.scale) ? p.scale : [p.scale, p.scale, p.scale];
		change({ keys: { ...(p.keys ?? {}), [which]: setKey(p.keys?.[which], k, value) } });
	}
	function removeSelected() {
		const p = selected();
		if (p) editor.attempt(() => editor.removePaste(p.id));
	}

	function drawClip() {
		const c = editor.clip;
		if (!c) return;
		clipInfo.textContent = `Clip ${c.name || c.id}: ${c.frames} frames (source ${c.start}–${c.end}), ${c.representations.mesh} as mesh, ${c.representations.differential} as stamps.`;
		exportLink.href = editor.api.authedUrl(`/clips/${c.id}/file`);
		exportLink.download = `${c.name || c.id}.stsclip`;
		exportLink.hidden = false;
	}

	function drawPastes() {
		list.replaceChildren(...editor.pastes.map((p) => {
			const clip = editor.clips.get(p.clip);
			const r = clip ? pasteRange(p, clip.frames) : { start: p.start_frame, end: p.start_frame };
			const item = el('li', { class: p.id === editor.selectedPaste ? 'selected' : '', dataset: { paste: p.id } }, [
				el('span', { text: `${p.id}: clip ${p.clip}, frames ${r.start}–${r.end}, at ${p.position.map((v) => v.toFixed(3)).join(', ')}` }),
			]);
			item.addEventListener('click', () => editor.selectPaste(p.id));
			return item;
		}));
		const p = selected();
		fields.hidden = !p;
		if (!p) return;
		// A field being typed in keeps what the user typed: the list refreshes on every change.
		const show = (row, value) => {
			if (document.activeElement !== row.input) row.input.value = value;
		};
		show(startFrame, p.start_frame);
		show(timeScale, p.time_scale);
		show(fadeIn, p.fade_in);
		show(fadeOut, p.fade_out);
		const k = p.keys ?? {};
		keys.textContent = Object.keys(k).length === 0 ? 'no keyframes' : Object.entries(k).map(([name, curve]) => `${name}: keys at ${curve.keys.map((x) => x[0].toFixed(1)).join(', ')}`).join('; ');
	}

	function drawHistory(h) {
		historyList.replaceChildren(...h.entries.map((e, i) => el('li', { class: i < h.position ? 'done' : 'undone', text: `${e.description} (r${e.revision})` })));
		undoButton.disabled = h.can_undo === false;
		redoButton.disabled = h.can_redo === false;
	}
	const undoButton = button('undo', () => editor.attempt(() => editor.undo()), { id: 'undo', title: 'ctrl+z' });
	const redoButton = button('redo', () => editor.attempt(() => editor.redo()), { id: 'redo', title: 'ctrl+shift+z' });

	const dom = panel('Clip and pastes', 'paste-panel', [
		el('div', { class: 'row' }, [
			button('copy', () => editor.attempt(() => editor.copy()), { id: 'copy', title: 'ctrl+c' }),
			button('cut', () => editor.attempt(() => editor.cut()), { id: 'cut', title: 'ctrl+x' }),
			button('paste', () => editor.attempt(() => editor.paste()), { id: 'paste', title: 'ctrl+v' }),
		]),
		clipInfo,
		el('div', { class: 'row' }, [button('import feature file', () => fileInput.click(), { id: 'import' }), fileInput, exportLink]),
		el('h3', { text: 'Pastes' }),
		list,
		fields,
		el('h3', { text: 'History' }),
		el('div', { class: 'row' }, [undoButton, redoButton]),
		historyList,
	]);

	editor.signals.clipChanged.add(drawClip);
	editor.signals.pastesChanged.add(drawPastes);
	editor.signals.pasteSelected.add(drawPastes);
	editor.signals.historyChanged.add(drawHistory);
	return { dom };
}

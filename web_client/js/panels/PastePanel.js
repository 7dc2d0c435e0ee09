// The clipboard and the pastes: copy, cut, paste, the feature file in and out; the selected
// paste's gizmo mode, start frame, time scale, fades, trajectory and keyframes; undo and redo.

import { el, panel, button, numberField } from './ui.js';
import { clipTimeAt, keyedValue, isKeyed, targetFrameOf, KEY_CHANNELS } from '../core/trajectory.js';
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
	const height = numberField('height', { value: 0, step: 0.01, id: 'paste-height' }, (v) => change({ height: v }));
	height.title = 'raises (or lowers) the clip\'s base along its up axis: drops move with it, open frames stay on the surface';
	const representation = el('select', { id: 'representation', title: 'how a copy stores open frames: auto chooses per frame; stamps are the paper\'s height fields; relative meshes are re-seated on the target surface' },
		[['auto', 'auto'], ['stamps', 'stamps'], ['relative', 'relative mesh']].map(([value, text]) => el('option', { value, text })));
	representation.addEventListener('change', () => (editor.representation = representation.value));
	const modeButtons = ['translate', 'rotate', 'scale'].map((m) => button(m, () => setGizmoMode(m), { id: `gizmo-${m}` }));
	const trajectoryToggle = el('input', { type: 'checkbox', id: 'edit-trajectory', onchange: () => {
		tools.trajectory = trajectoryToggle.checked;
		viewport.placeGizmo();
	} });
	const keys = el('div', { class: 'keys', id: 'keys' });
	const keyChannel = el('select', { id: 'key-channel', title: 'the parameter to key' }, KEY_CHANNELS.map((c) => el('option', { value: c, text: c })));
	const keyInterpolation = el('select', { id: 'key-interpolation', title: 'interpolation of the new key\'s curve' },
		['linear', 'smooth'].map((i) => el('option', { value: i, text: i })));
	const keyWeight = numberField('weight', { value: 1, step: 0.1, min: 0, id: 'key-weight' }, () => {});
	const deleteKeyButton = button('delete key', () => editor.attempt(() => editor.deleteSelected()), { id: 'key-delete', title: 'delete', disabled: true });
	fields.append(
		el('div', { class: 'row' }, modeButtons),
		startFrame, timeScale, fadeIn, fadeOut, height,
		el('label', { class: 'row' }, [trajectoryToggle, el('span', { text: 'edit the trajectory (drag any point of the path)' })]),
		el('div', { class: 'row' }, [keyChannel, keyInterpolation, button('key here', () => keyHere(), { id: 'key-here', title: 'key the parameter at the playhead' })]),
		keyWeight,
		keys,
		el('div', { class: 'row' }, [deleteKeyButton, button('remove paste', () => removeSelected(), { id: 'remove-paste' })]),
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
	/**
	 * Keys the chosen parameter at the playhead's clip time with the value shown there (its keyed
	 * value, else the paste's constant); a weight key takes the weight field.
	 */
	function keyHere() {
		const p = selected();
		if (!p) return;
		const t = Math.max(0, clipTimeAt(p, editor.frame));
		const channel = keyChannel.value;
		const value = channel === 'weight' ? Number(keyWeight.input.value) : keyedValue(p, channel, t);
		editor.attempt(() => editor.setKey(p.id, channel, t, value, keyInterpolation.value));
	}
	function removeSelected() {
		const p = selected();
		if (p) editor.attempt(() => editor.removePaste(p.id));
	}

	function drawClip() {
		const c = editor.clip;
		if (!c) return;
		const r = c.representations;
		const kinds = [[r.mesh, 'as mesh'], [r.differential, 'as stamps'], [r.relative_mesh ?? 0, 'as relative meshes'], [r.stitched_mesh ?? 0, 'as stitched meshes']];
		clipInfo.textContent = `Clip ${c.name || c.id}: ${c.frames} frames (source ${c.start}–${c.end}), ` +
			kinds.filter(([n]) => n > 0).map(([n, how]) => `${n} ${how}`).join(', ') + ` (${c.representation ?? 'auto'}).`;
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
		show(height, p.height ?? 0);
		drawKeys(p);
	}

	/** One row per keyed parameter: its interpolation (changeable) and its keys, each selectable. */
	function drawKeys(p) {
		const curves = KEY_CHANNELS.filter((c) => isKeyed(p, c));
		const chosen = editor.selectedKey;
		deleteKeyButton.disabled = !chosen;
		if (curves.length === 0) return keys.replaceChildren(el('span', { text: 'no keyframes' }));
		keys.replaceChildren(...curves.map((channel) => {
			const curve = p.keys[channel];
			const interpolation = el('select', { class: 'key-interpolation', dataset: { channel } }, ['linear', 'smooth'].map((i) => el('option', { value: i, text: i })));
			interpolation.value = curve.interpolation;
			interpolation.addEventListener('change', () => editor.attempt(() => editor.setInterpolation(p.id, channel, interpolation.value)));
			const marks = curve.keys.map(([t]) => {
				const isChosen = chosen && chosen.pasteId === p.id && chosen.channel === channel && chosen.t === t;
				return button(t.toFixed(1), () => {
					editor.selectKey({ pasteId: p.id, channel, t });
					editor.setFrame(targetFrameOf(p, t));
				}, { class: isChosen ? 'key selected' : 'key', dataset: { channel, t: String(t) }, title: `select the ${channel} key at clip time ${t} (delete removes it)` });
			});
			return el('div', { class: 'row key-row' }, [el('span', { text: channel }), interpolation, ...marks]);
		}));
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
			button('place…', () => editor.attempt(() => editor.armPlacement()), { id: 'place', title: 'paste with the base on the point you click next' }),
		]),
		el('label', { class: 'row' }, [el('span', { text: 'store open frames as' }), representation]),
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
	editor.signals.keySelected.add(() => {
		const p = selected();
		if (p) drawKeys(p);
	});
	editor.signals.historyChanged.add(drawHistory);
	return { dom };
}

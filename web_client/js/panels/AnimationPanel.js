// The animations: the list to choose from, the form to load one from the data root, and export
// of the edited frames with a progress bar and a download link.

import { el, panel, button } from './ui.js';

export function AnimationPanel(editor, open) {
	const select = el('select', { id: 'animation-select' });
	select.addEventListener('change', () => select.value && open(select.value));
	const source = el('input', { type: 'text', placeholder: 'folder or pattern in the data root, e.g. splash-flip-64', id: 'load-source' });
	const loadForm = el('form', { class: 'row', id: 'load-form' }, [source, el('button', { type: 'submit', text: 'load' })]);
	loadForm.addEventListener('submit', (e) => {
		e.preventDefault();
		const s = source.value.trim();
		if (!s) return;
		editor.attempt(async () => {
			const id = await editor.loadAnimation(s);
			await refresh();
			await open(id);
		});
	});

	const format = el('select', { id: 'export-format' }, ['obj', 'ply', 'bobj'].map((f) => el('option', { value: f, text: f })));
	const exportProgress = el('progress', { id: 'export-progress', max: 1, value: 0 });
	const download = el('a', { id: 'export-download', text: 'download zip', hidden: true });
	const exportButton = button('export edited frames', () => editor.attempt(async () => {
		download.hidden = true;
		exportProgress.value = 0;
		exportButton.disabled = true;
		try {
			const job = await editor.exportFrames({ format: format.value, edited: true });
			exportProgress.value = 1;
			download.href = editor.api.authedUrl(`/jobs/${job.id}/result`);
			download.hidden = false;
			editor.signals.status.dispatch(`Export done: ${job.result.frames} frames, ${job.result.bytes} bytes.`);
		} finally {
			exportButton.disabled = false;
		}
	}), { id: 'export' });
	editor.signals.jobProgress.add((j) => {
		if (j.label === 'export') exportProgress.value = j.state === 'done' ? 1 : j.progress;
	});

	async function refresh() {
		const list = await editor.api.listAnimations();
		select.replaceChildren(el('option', { value: '', text: list.length ? 'choose an animation…' : 'no animation loaded' }), ...list.map((a) => el('option', {
			value: a.id,
			text: `${a.name} (${a.frames ?? '…'} frames${a.state && a.state !== 'ready' ? ', ' + a.state : ''})`,
			disabled: a.state && a.state !== 'ready',
		})));
		if (editor.animationId) select.value = editor.animationId;
		return list;
	}
	editor.signals.animationLoaded.add((a) => (select.value = a.id));

	const dom = panel('Animation', 'animation-panel', [
		select,
		loadForm,
		el('div', { class: 'row' }, [format, exportButton]),
		el('div', { class: 'row' }, [exportProgress, download]),
	]);
	return { dom, refresh };
}

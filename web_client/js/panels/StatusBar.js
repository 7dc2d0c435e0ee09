// Errors in words, status messages, and one progress bar per long job.

import { el } from './ui.js';

export function StatusBar(editor) {
	const message = el('div', { id: 'message', role: 'status' });
	const jobs = el('div', { id: 'jobs' });
	const dom = el('div', { id: 'statusbar' }, [message, jobs]);
	const bars = new Map();

	function show(text, kind) {
		message.textContent = text;
		message.className = kind;
	}
	editor.signals.error.add((words) => show(words, 'error'));
	editor.signals.status.add((words) => show(words, 'info'));
	editor.signals.jobProgress.add(({ label, progress, state }) => {
		let bar = bars.get(label);
		if (!bar) {
			bar = el('div', { class: 'job', dataset: { job: label } }, [el('span', { text: label }), el('progress', { max: 1, value: 0 })]);
			bars.set(label, bar);
			jobs.append(bar);
		}
		bar.querySelector('progress').value = state === 'done' ? 1 : progress;
		bar.dataset.state = state;
		if (['done', 'failed', 'cancelled'].includes(state)) {
			setTimeout(() => {
				if (bar.dataset.state === state) {
					bar.remove();
					bars.delete(label);
				}
			}, 4000);
		}
	});
	return { dom };
}

// The detected features with their ranges and stats; click selects, shift-click groups.

import { el, panel } from './ui.js';

export function FeatureList(editor) {
	const body = el('tbody');
	const count = el('span', { class: 'count', id: 'feature-count' });
	const dom = panel('Features', 'feature-list', [
		count,
		el('table', {}, [el('thead', {}, el('tr', {}, ['id', 'frames', 'verts', 'area', 'volume'].map((h) => el('th', { text: h })))), body]),
	]);

	function draw() {
		count.textContent = `${editor.features.length} features`;
		body.replaceChildren(...editor.features.map((f) => {
			const n = f.frames.length;
			const mean = (key) => f.frames.reduce((s, fr) => s + fr[key], 0) / Math.max(1, n);
			const row = el('tr', { class: editor.selection.includes(f.id) ? 'selected' : '', dataset: { feature: f.id } }, [
				el('td', { text: String(f.id) }),
				el('td', { text: `${f.start}–${f.end}` }),
				el('td', { text: String(Math.round(mean('vertices'))) }),
				el('td', { text: mean('area').toPrecision(3) }),
				el('td', { text: mean('volume').toPrecision(3) }),
			]);
			row.addEventListener('click', (e) => {
				editor.select(f.id, e.shiftKey);
				if (editor.frame < f.start || editor.frame > f.end) editor.setFrame(f.start);
			});
			return row;
		}));
	}
	editor.signals.featuresChanged.add(draw);
	editor.signals.selectionChanged.add(draw);
	return { dom };
}

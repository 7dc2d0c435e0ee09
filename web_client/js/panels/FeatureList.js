// The detected features with their ranges and stats; click selects, shift-click groups.

import { el, panel } from './ui.js';

export function FeatureList(editor) {
	const body = el('tbody');
	const count = el('span', { class: 'count', id: 'feature-count' });
	// The domain's boundary (the wall meniscus) is hidden from the list, the bars and picks unless shown.
	const boundary = el('input', { type: 'checkbox', id: 'show-boundary' });
	boundary.addEventListener('change', () => {
		editor.showBoundary = boundary.checked;
		editor.refreshFeatures();
	});
	const dom = panel('Features', 'feature-list', [
		count,
		el('label', { class: 'switch' }, [boundary, ' show boundary']),
		el('table', {}, [el('thead', {}, el('tr', {}, ['feature', 'frames', 'parts', 'verts', 'area', 'volume'].map((h) => el('th', { text: h })))), body]),
	]);

	function draw() {
		// Noise (short or tiny features) is folded away unless selected (a click picked it).
		const shown = editor.features.filter((f) => !f.noise || editor.selection.includes(f.id));
		const folded = editor.features.length - shown.length;
		count.textContent = `${shown.length} features` + (folded ? ` (${folded} small ones folded)` : '');
		body.replaceChildren(...shown.map((f) => {
			const n = f.frames.length;
			const mean = (key) => f.frames.reduce((s, fr) => s + fr[key], 0) / Math.max(1, n);
			const row = el('tr', { class: editor.selection.includes(f.id) ? 'selected' : '', dataset: { feature: f.id } }, [
				el('td', { text: f.name || f.label || String(f.id), title: `id ${f.id}` }),
				el('td', { text: `${f.start}–${f.end}` }),
				el('td', { text: String(f.max_parts ?? 1) }),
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

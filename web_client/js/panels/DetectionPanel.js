// Detection (paper section 4): the curvature colour map and its legend, beta/gamma/lambda, the
// morphology steps in order, and the paint brush. Sliders re-detect as they move (the latest
// value wins; a request in flight is never queued twice).

import { el, panel, slider, button } from './ui.js';
import { curvatureLegend } from '../core/colormap.js';

export function DetectionPanel(editor, tools) {
	const legendBar = el('div', { class: 'legend-bar' });
	const legendTicks = el('div', { class: 'legend-ticks' });
	const legend = el('div', { class: 'legend', id: 'legend' }, [legendBar, legendTicks, el('div', { class: 'legend-keys' }, [
		el('span', { class: 'swatch region' }), el('span', { text: 'region R (curvature > γ)' }),
		el('span', { class: 'swatch selected' }), el('span', { text: 'selected feature' }),
	])]);

	function drawLegend() {
		const mode = editor.display.mode === 'magnitude' ? 'magnitude' : 'curvature';
		const { gradient, ticks } = curvatureLegend(editor.detection.gamma, editor.colorRange, mode);
		legendBar.style.background = gradient;
		legendTicks.replaceChildren(...ticks.map((t) => el('span', { text: t.label, style: `left:${(t.position * 100).toFixed(1)}%` })));
	}

	// ---- live detection: at most one PUT in flight, then the newest parameters
	const busy = el('span', { class: 'busy', text: 'detecting…', hidden: true });
	let pending = null;
	let running = false;
	async function detect(change) {
		pending = { ...(pending ?? {}), ...change };
		if (running) return;
		running = true;
		busy.hidden = false;
		while (pending) {
			const p = pending;
			pending = null;
			await editor.attempt(() => editor.setDetection(p));
		}
		running = false;
		busy.hidden = true;
	}

	const beta = slider('β diffusion', { min: 0, max: 60, step: 1, value: editor.detection.beta, id: 'beta' }, (v) => detect({ beta: v }));
	const gamma = slider('γ threshold', { min: -20, max: 120, step: 1, value: editor.detection.gamma, id: 'gamma' }, (v) => {
		editor.detection.gamma = v;
		drawLegend();
		detect({ gamma: v });
	});
	const lambda = slider('λ factor', { min: 0.05, max: 1, step: 0.05, value: editor.detection.lambda, id: 'lambda' }, (v) => detect({ lambda: v }));

	// ---- morphology: the steps in order, each removable; buttons add one
	const steps = el('ol', { class: 'morphology', id: 'morphology' });
	const order = el('input', { type: 'number', min: 0, max: 50, value: 2, step: 1, id: 'morph-order', title: 'order (rings)' });
	function drawSteps() {
		const list = editor.detection.morphology ?? [];
		steps.replaceChildren(...list.map((s, i) => el('li', {}, [
			el('span', { text: `${s.op} ${s.order ?? 1}` }),
			button('×', () => detect({ morphology: list.filter((_, j) => j !== i) }), { title: 'remove this step' }),
		])));
	}
	const addStep = (op) => () => detect({ morphology: [...(editor.detection.morphology ?? []), { op, order: Math.max(0, Number(order.value) | 0) }] });

	// ---- display and paint brush
	const setMapMode = () => {
		editor.display.mode = !curvatureToggle.checked ? 'plain' : magnitudeToggle.checked ? 'magnitude' : 'curvature';
		drawLegend();
		editor.signals.displayChanged.dispatch(editor.display);
	};
	const curvatureToggle = el('input', { type: 'checkbox', checked: true, id: 'show-curvature', onchange: setMapMode });
	const magnitudeToggle = el('input', { type: 'checkbox', id: 'curvature-magnitude', onchange: setMapMode, title: 'colour |curvature| instead of its signed value' });
	const regionToggle = el('input', { type: 'checkbox', checked: true, id: 'show-region', onchange: () => {
		editor.display.showRegion = regionToggle.checked;
		editor.signals.displayChanged.dispatch(editor.display);
	} });
	const paintToggle = el('input', { type: 'checkbox', id: 'paint', onchange: () => (tools.paint = paintToggle.checked) });
	const paintMode = el('select', { id: 'paint-mode', onchange: () => (tools.paintMode = paintMode.value) }, [el('option', { value: 'add', text: 'add' }), el('option', { value: 'remove', text: 'remove' })]);
	const radius = slider('radius', { min: 0.005, max: 0.2, step: 0.005, value: tools.paintRadius, id: 'paint-radius' }, (v) => (tools.paintRadius = v));

	const dom = panel('Detection', 'detection-panel', [
		legend,
		el('div', { class: 'row' }, [el('label', {}, [curvatureToggle, ' curvature map']), el('label', {}, [magnitudeToggle, ' |curv|']), el('label', {}, [regionToggle, ' region']), busy]),
		beta, gamma, lambda,
		el('h3', { text: 'Morphology (in order)' }),
		steps,
		el('div', { class: 'row' }, [order, ...['close', 'open', 'dilate', 'erode'].map((op) => button(op, addStep(op), { id: `morph-${op}` }))]),
		el('h3', { text: 'Paint brush' }),
		el('div', { class: 'row' }, [el('label', {}, [paintToggle, ' paint (click the surface)']), paintMode]),
		radius,
	]);

	editor.signals.detectionChanged.add((d) => {
		beta.set(d.beta);
		gamma.set(d.gamma);
		lambda.set(d.lambda);
		drawSteps();
		drawLegend();
	});
	drawLegend();
	drawSteps();
	return { dom };
}

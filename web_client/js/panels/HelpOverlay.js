// The keyboard shortcuts, listed from the same table that dispatches them (core/keymap.js).

import { el, button } from './ui.js';
import { SHORTCUTS } from '../core/keymap.js';

export function HelpOverlay() {
	const dom = el('div', { id: 'help', class: 'overlay', hidden: true }, [
		el('div', { class: 'overlay-box' }, [
			el('h2', { text: 'Keyboard shortcuts' }),
			el('table', {}, SHORTCUTS.map((s) => el('tr', {}, [el('td', {}, el('kbd', { text: s.keys })), el('td', { text: s.describe })]))),
			el('p', { text: 'Mouse: left drag orbits, right drag pans, wheel zooms; click picks a feature, shift-click adds it to the selection.' }),
			button('close', () => (dom.hidden = true)),
		]),
	]);
	dom.addEventListener('click', (e) => {
		if (e.target === dom) dom.hidden = true;
	});
	return { dom, toggle: () => (dom.hidden = !dom.hidden) };
}

// Small DOM builders shared by the panels (the three.js editor's ui.js, reduced to what is used).

export function el(tag, props = {}, children = []) {
	const node = document.createElement(tag);
	for (const [k, v] of Object.entries(props)) {
		if (k === 'class') node.className = v;
		else if (k === 'text') node.textContent = v;
		else if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
		else if (k === 'dataset') Object.assign(node.dataset, v);
		else if (v !== undefined && v !== null && v !== false) node.setAttribute(k, v === true ? '' : v);
	}
	for (const c of [].concat(children)) if (c !== null && c !== undefined) node.append(c);
	return node;
}

export function panel(title, id, children) {
	return el('section', { class: 'panel', id }, [el('h2', { text: title }), ...children]);
}

/** A labelled range slider with its value shown; onInput(value) on every move. */
export function slider(label, { min, max, step, value, id }, onInput) {
	const output = el('output', { text: String(value) });
	const input = el('input', { type: 'range', min, max, step, value, id });
	input.addEventListener('input', () => {
		output.textContent = input.value;
		onInput(Number(input.value));
	});
	const row = el('label', { class: 'row' }, [el('span', { text: label }), input, output]);
	row.set = (v) => {
		input.value = v;
		output.textContent = String(v);
	};
	row.input = input;
	return row;
}

export function numberField(label, { value, step = 'any', min, id }, onChange) {
	const input = el('input', { type: 'number', value, step, min, id });
	input.addEventListener('change', () => onChange(Number(input.value)));
	const row = el('label', { class: 'row' }, [el('span', { text: label }), input]);
	row.input = input;
	return row;
}

export function button(text, onClick, props = {}) {
	return el('button', { type: 'button', text, onclick: onClick, ...props });
}

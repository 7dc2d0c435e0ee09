// The feature library: thumbnails, search, tags, private or shared; save the current clip, take an
// item's clip to paste it, and change the name, tags and visibility of one's own items after saving.

import { el, panel, button } from './ui.js';

export function LibraryPanel(editor, user) {
	const query = el('input', { type: 'search', placeholder: 'search name or tag', id: 'library-q' });
	const tag = el('input', { type: 'text', placeholder: 'tag', id: 'library-tag', size: 8 });
	const items = el('ul', { class: 'library', id: 'library-items' });
	const name = el('input', { type: 'text', placeholder: 'name', id: 'library-name' });
	const tags = el('input', { type: 'text', placeholder: 'tags, comma separated', id: 'library-tags' });
	const visibility = el('select', { id: 'library-visibility' }, [el('option', { value: 'private', text: 'private' }), el('option', { value: 'shared', text: 'shared' })]);

	let timer = 0;
	const search = () => {
		clearTimeout(timer);
		timer = setTimeout(refresh, 200);
	};
	query.addEventListener('input', search);
	tag.addEventListener('input', search);

	async function refresh() {
		await editor.attempt(async () => {
			const list = await editor.api.library(query.value, tag.value);
			items.replaceChildren(...list.map((item) => el('li', { dataset: { item: item.id } }, [
				el('img', { src: editor.api.authedUrl(`/library/${item.id}/thumbnail.png`), alt: item.name, width: 64, height: 64, loading: 'lazy' }),
				el('div', {}, [
					el('strong', { text: item.name }),
					el('div', { class: 'tags', text: `${item.visibility} · ${item.owner}${item.tags.length ? ' · ' + item.tags.join(', ') : ''}` }),
					el('div', { class: 'row' }, [
						button('paste', () => editor.attempt(async () => {
							editor.setClip(await editor.api.clipFromLibrary(item.id));
							await editor.paste();
						})),
						button('place…', () => editor.attempt(async () => editor.armPlacement(await editor.api.clipFromLibrary(item.id))), {
							class: 'place', title: 'paste it with its base on the point of the surface you click next',
						}),
						item.owner === user ? button('delete', () => editor.attempt(async () => {
							await editor.api.deleteLibraryItem(item.id);
							await refresh();
						})) : null,
					]),
					item.owner === user ? editRow(item) : null,
				]),
			])));
		});
	}

	/** The owner's name, tags and visibility of an item, changed in place (PATCH /library/{id}). */
	function editRow(item) {
		const itemName = el('input', { type: 'text', class: 'item-name', value: item.name, size: 12, title: 'name' });
		const itemTags = el('input', { type: 'text', class: 'item-tags', value: item.tags.join(', '), size: 12, title: 'tags, comma separated' });
		const itemVisibility = el('select', { class: 'item-visibility' }, ['private', 'shared'].map((v) => el('option', { value: v, text: v })));
		itemVisibility.value = item.visibility;
		const update = () => editor.attempt(async () => {
			// An empty name is sent as it is, for the server to refuse in words.
			const updated = await editor.api.updateLibraryItem(item.id, { name: itemName.value.trim(), tags: splitTags(itemTags.value), visibility: itemVisibility.value });
			editor.signals.status.dispatch(`Updated library item ${updated.name}.`);
			await refresh();
		});
		return el('div', { class: 'row' }, [itemName, itemTags, itemVisibility, button('update', update, { class: 'item-update' })]);
	}

	async function save() {
		if (!editor.clip) return editor.report(new Error('Nothing to save: copy a feature first.'));
		await editor.attempt(async () => {
			await editor.api.addToLibrary({
				clip: editor.clip.id,
				name: name.value.trim() || editor.clip.name || editor.clip.id,
				tags: splitTags(tags.value),
				visibility: visibility.value,
			});
			editor.signals.status.dispatch('Saved to the library.');
			await refresh();
		});
	}

	const dom = panel('Library', 'library-panel', [
		el('div', { class: 'row' }, [query, tag]),
		items,
		el('h3', { text: 'Save the current clip' }),
		el('div', { class: 'row' }, [name, tags, visibility, button('save', save, { id: 'library-save' })]),
	]);
	editor.signals.animationLoaded.add(refresh);
	return { dom, refresh };
}

/** Tags typed as a comma-separated list. */
function splitTags(text) {
	return text.split(',').map((t) => t.trim()).filter(Boolean);
}

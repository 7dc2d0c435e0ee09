// Every edit is a command with execute, undo, redo and a JSON form (the three.js editor's model).
// Execute calls the edit route; undo and redo call the server's /undo and /redo, whose history is
// the truth, so a command never re-implements an edit locally. No DOM: they only need the editor's
// `api`, `animationId` and `applyChange(result)`.

class ServerCommand {
	constructor(editor, type, name) {
		this.editor = editor;
		this.type = type;
		this.name = name;
	}

	async undo() {
		const editor = this.editor;
		editor.applyChange(await editor.api.undo(editor.animationId), 'undo ' + this.name);
	}

	async redo() {
		const editor = this.editor;
		editor.applyChange(await editor.api.redo(editor.animationId), 'redo ' + this.name);
	}

	toJSON() {
		return { type: this.type, name: this.name, ...this.state() };
	}
}

/** Pastes a clip: POST .../pastes. */
export class AddPasteCommand extends ServerCommand {
	constructor(editor, fields) {
		super(editor, 'AddPaste', `paste ${fields.clip}`);
		this.fields = fields;
		this.pasteId = null;
	}

	async execute() {
		const editor = this.editor;
		const result = await editor.api.createPaste(editor.animationId, this.fields);
		this.pasteId = result.id;
		editor.applyChange(result, this.name);
		editor.selectPaste(result.id);
	}

	state() {
		return { fields: this.fields, pasteId: this.pasteId };
	}
}

/** Changes some fields of a paste (a gizmo drag, a retime, a fade, a trajectory point): PATCH. */
export class SetPasteCommand extends ServerCommand {
	constructor(editor, pasteId, fields, previous) {
		super(editor, 'SetPaste', `change paste ${pasteId} (${Object.keys(fields).join(', ')})`);
		this.pasteId = pasteId;
		this.fields = fields;
		this.previous = previous;
	}

	async execute() {
		const editor = this.editor;
		editor.applyChange(await editor.api.patchPaste(editor.animationId, this.pasteId, this.fields), this.name);
	}

	state() {
		return { pasteId: this.pasteId, fields: this.fields, previous: this.previous };
	}
}

/** Removes a paste: DELETE. */
export class RemovePasteCommand extends ServerCommand {
	constructor(editor, pasteId) {
		super(editor, 'RemovePaste', `remove paste ${pasteId}`);
		this.pasteId = pasteId;
	}

	async execute() {
		const editor = this.editor;
		editor.applyChange(await editor.api.deletePaste(editor.animationId, this.pasteId), this.name);
		editor.selectPaste(null);
	}

	state() {
		return { pasteId: this.pasteId };
	}
}

/** Cuts features into a clip: POST /clips mode cut, which is an undoable edit of the animation. */
export class CutCommand extends ServerCommand {
	constructor(editor, features) {
		super(editor, 'Cut', `cut features ${features.join(', ')}`);
		this.features = features;
		this.clipId = null;
	}

	async execute() {
		const editor = this.editor;
		const clip = await editor.api.createClip(editor.animationId, this.features, 'cut', editor.representation);
		this.clipId = clip.id;
		editor.setClip(clip);
		editor.applyChange({ revision: clip.revision, frames: rangeOf(clip.start, clip.end) }, this.name);
	}

	state() {
		return { features: this.features, clipId: this.clipId };
	}
}

function rangeOf(start, end) {
	const out = [];
	for (let t = start; t <= end; ++t) out.push(t);
	return out;
}

/** Rebuilds a command from its JSON form (for a saved session or a test). */
export function commandFromJSON(editor, json) {
	switch (json.type) {
		case 'AddPaste': {
			const c = new AddPasteCommand(editor, json.fields);
			c.pasteId = json.pasteId;
			return c;
		}
		case 'SetPaste':
			return new SetPasteCommand(editor, json.pasteId, json.fields, json.previous);
		case 'RemovePaste':
			return new RemovePasteCommand(editor, json.pasteId);
		case 'Cut': {
			const c = new CutCommand(editor, json.features);
			c.clipId = json.clipId;
			return c;
		}
		default:
			throw new Error(`unknown command type '${json.type}'`);
	}
}

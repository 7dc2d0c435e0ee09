// Every edit is a named command that calls its edit route (the three.js editor's model). Undo and
// redo are not commands' own: the server's history is the animation's, shared by every session, so
// the editor undoes through POST /undo and names the step from GET /history. No DOM: a command only
// needs the editor's `api`, `animationId` and `applyChange(result)`.

class ServerCommand {
	constructor(editor, name) {
		this.editor = editor;
		this.name = name;
	}
}

/** Pastes a clip: POST .../pastes. */
export class AddPasteCommand extends ServerCommand {
	constructor(editor, fields) {
		super(editor, `paste ${fields.clip}`);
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
}

/** Changes some fields of a paste (a gizmo drag, a retime, a fade, a trajectory point): PATCH. */
export class SetPasteCommand extends ServerCommand {
	constructor(editor, pasteId, fields) {
		super(editor, `change paste ${pasteId} (${Object.keys(fields).join(', ')})`);
		this.pasteId = pasteId;
		this.fields = fields;
	}

	async execute() {
		const editor = this.editor;
		editor.applyChange(await editor.api.patchPaste(editor.animationId, this.pasteId, this.fields), this.name);
	}
}

/** Removes a paste: DELETE. */
export class RemovePasteCommand extends ServerCommand {
	constructor(editor, pasteId) {
		super(editor, `remove paste ${pasteId}`);
		this.pasteId = pasteId;
	}

	async execute() {
		const editor = this.editor;
		editor.applyChange(await editor.api.deletePaste(editor.animationId, this.pasteId), this.name);
		editor.selectPaste(null);
	}
}

/** Cuts features into a clip: POST /clips mode cut, which is an undoable edit of the animation. */
export class CutCommand extends ServerCommand {
	constructor(editor, features) {
		super(editor, `cut features ${features.join(', ')}`);
		this.features = features;
		this.clipId = null;
	}

	async execute() {
		const editor = this.editor;
		const clip = await editor.takeClip(editor.api.createClip(editor.animationId, this.features, 'cut', editor.representation));
		this.clipId = clip.id;
		editor.applyChange({ revision: clip.revision, frames: rangeOf(clip.start, clip.end) }, this.name);
	}
}

function rangeOf(start, end) {
	const out = [];
	for (let t = start; t <= end; ++t) out.push(t);
	return out;
}

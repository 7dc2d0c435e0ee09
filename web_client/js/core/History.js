// The undo and redo stacks of command objects (the three.js editor's History). The server's history
// is the truth: a command's undo and redo call POST /undo and /redo; these stacks only remember
// which command each step was, to name it and replay it. Pure: no DOM.

export class History {
	constructor() {
		this.undos = [];
		this.redos = [];
	}

	/** Runs a new command and records it; the redo stack is cleared (as on the server). */
	async execute(command) {
		await command.execute();
		this.undos.push(command);
		this.redos = [];
	}

	/** Undoes the last command; returns it, or null when there is none here. */
	async undo() {
		const command = this.undos.pop();
		if (!command) return null;
		try {
			await command.undo();
		} catch (error) {
			this.undos.push(command);
			throw error;
		}
		this.redos.push(command);
		return command;
	}

	async redo() {
		const command = this.redos.pop();
		if (!command) return null;
		try {
			await command.redo();
		} catch (error) {
			this.redos.push(command);
			throw error;
		}
		this.undos.push(command);
		return command;
	}

	clear() {
		this.undos = [];
		this.redos = [];
	}

	toJSON() {
		return { undos: this.undos.map((c) => c.toJSON()), redos: this.redos.map((c) => c.toJSON()) };
	}
}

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
	undo() {
		return this.move(this.undos, this.redos, (c) => c.undo());
	}

	/** Redoes the last undone command; returns it, or null when there is none here. */
	redo() {
		return this.move(this.redos, this.undos, (c) => c.redo());
	}

	/** Runs the top command of `from` and moves it onto `to`; on failure it stays where it was. */
	async move(from, to, run) {
		const command = from.pop();
		if (!command) return null;
		try {
			await run(command);
		} catch (error) {
			from.push(command);
			throw error;
		}
		to.push(command);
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

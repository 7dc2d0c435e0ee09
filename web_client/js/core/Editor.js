// The editor's state and its actions (the three.js editor's Editor): the animation, the playhead,
// detection, features, selection, the current clip, the pastes and the command history. Panels
// read it and change it only through these methods; every change is announced on `signals`.
// No DOM and no WebGL, so it runs under node with a fake Api.

import { createSignals, SIGNAL_NAMES } from './Signals.js';
import { AddPasteCommand, SetPasteCommand, RemovePasteCommand, CutCommand } from '../commands/Commands.js';
import { wrapFrame, stepFrame } from './timeline.js';
import { setKey, removeKey, hasKey } from './trajectory.js';

export const DEFAULT_DETECTION = {
	beta: 10,
	gamma: 25,
	lambda: 1,
	threshold: 'signed',
	morphology: [{ op: 'close', order: 4 }],
};

export class Editor {
	constructor(api) {
		this.api = api;
		this.signals = createSignals(SIGNAL_NAMES);
		this.animation = null;
		this.animationId = null;
		this.revision = 0;
		this.frame = 0;
		this.playing = false;
		this.scrubbing = false;
		this.loop = true;
		this.fps = 24;
		this.detection = { ...DEFAULT_DETECTION };
		this.detected = false;
		/** The detection's colour-map range (server `color_range`), null before a detection. */
		this.colorRange = null;
		this.features = [];
		/** Whether lists, bars and picks offer the domain's boundary (the wall meniscus); off by default. */
		this.showBoundary = false;
		this.selection = [];
		this.clip = null;
		/** The copy or cut whose clip is about to become `clip` (takeClip), or null. */
		this.clipInFlight = null;
		this.pastes = [];
		this.clips = new Map();
		/** How copies and cuts store open frames (POST /clips `representation`). */
		this.representation = 'auto';
		/** Whether the next click on the surface places the current clip (armPlacement). */
		this.placing = false;
		this.selectedPaste = null;
		this.selectedKey = null; // {pasteId, channel, t}: what the delete key removes first
		this.display = { mode: 'curvature', showRegion: true };
		this.serverHistory = null;
		this.lastCommand = null; // the last edit this session made
		this.detectionSerial = 0;
	}

	// ---- errors and progress: panels show them
	report(error) {
		const words = error && error.message ? error.message : String(error);
		this.signals.error.dispatch(words);
	}

	/** Runs an async action, reporting its failure in words instead of throwing. */
	async attempt(fn) {
		try {
			return await fn();
		} catch (error) {
			if (error && error.name === 'AbortError') return undefined;
			this.report(error);
			return undefined;
		}
	}

	// ---- animation
	async openAnimation(id) {
		const animation = await this.api.getAnimation(id);
		this.animation = animation;
		this.animationId = id;
		this.revision = animation.revision;
		this.frame = 0;
		this.selection = [];
		this.selectedPaste = null;
		this.lastCommand = null;
		const detection = await this.api.getDetection(id);
		this.detected = detection.detected;
		const { detected, color_range: colorRange, ...parameters } = detection;
		this.detection = parameters;
		this.colorRange = colorRange ?? null;
		this.signals.animationLoaded.dispatch(animation);
		this.signals.detectionChanged.dispatch(this.detection);
		if (!this.detected) await this.setDetection(this.detection);
		else await this.refreshFeatures();
		await this.refreshPastes();
		await this.refreshHistory();
	}

	/** Loads a sequence from the data root; follows the loading job; resolves to the new id. */
	async loadAnimation(source, name) {
		const accepted = await this.api.loadAnimation(source, name);
		await this.api.followJob(accepted.job, (job) => this.progress(`load ${source}`, job), `load '${source}'`);
		return accepted.id;
	}

	progress(label, job) {
		this.signals.jobProgress.dispatch({ label, progress: job.progress ?? 0, state: job.state });
	}

	get frames() {
		return this.animation ? this.animation.frames : 0;
	}

	// ---- playhead
	setFrame(t) {
		const f = wrapFrame(t, this.frames, true);
		if (f === this.frame) return;
		this.frame = f;
		this.signals.frameChanged.dispatch(f);
	}

	step(delta) {
		this.setFrame(stepFrame(this.frame, delta, this.frames, this.loop));
	}

	setPlaying(playing) {
		this.playing = playing;
		this.signals.playStateChanged.dispatch(playing);
	}

	/** The timeline's playhead is being dragged (frames come as proxies meanwhile, like playing). */
	setScrubbing(scrubbing) {
		if (this.scrubbing === scrubbing) return;
		this.scrubbing = scrubbing;
		this.signals.playStateChanged.dispatch(this.playing);
	}

	/** Whether the playhead moves: playing or scrubbing. */
	moving() {
		return this.playing || this.scrubbing;
	}

	// ---- detection (not undoable on the server: the parameters are state, not edits)
	/**
	 * Sets the detection parameters and re-detects. Calls that overlap (a slider moving) are
	 * resolved in order: only the latest one's result is applied. The frames around the playhead
	 * come first: once the server has them (`ready_frames`), they are shown with the new region
	 * while the rest of the sequence is detected.
	 */
	async setDetection(parameters) {
		const serial = ++this.detectionSerial;
		this.detection = { ...this.detection, ...parameters };
		this.signals.detectionChanged.dispatch(this.detection);
		const body = pickDetectionFields(this.detection);
		let result = await this.api.putDetection(this.animationId, body, this.frame);
		if (result && result.job && result.revision === undefined) {
			let previewed = false;
			const preview = (frames) => {
				if (previewed || !frames || serial !== this.detectionSerial) return;
				previewed = true;
				this.signals.detectionPreviewed.dispatch(frames);
			};
			preview(result.ready_frames);
			const job = await this.api.followJob(result.job, (j) => {
				this.progress('detect features', j);
				preview(j.ready_frames);
			}, 'detect features');
			result = job.result;
		}
		if (serial !== this.detectionSerial) return;
		this.detected = true;
		if (result.color_range) {
			this.colorRange = result.color_range;
			this.signals.detectionChanged.dispatch(this.detection);
		}
		this.applyChange({ revision: result.revision, frames: null, description: 'detection' });
		await this.refreshFeatures();
	}

	async paint(stroke) {
		const result = await this.api.paint(this.animationId, stroke);
		this.applyChange({ revision: result.revision, frames: [stroke.frame], description: 'paint' });
		await this.refreshFeatures();
	}

	async refreshFeatures() {
		this.features = await this.api.features(this.animationId, this.showBoundary);
		const ids = new Set(this.features.map((f) => f.id));
		this.selection = this.selection.filter((id) => ids.has(id));
		this.signals.featuresChanged.dispatch(this.features);
		this.signals.selectionChanged.dispatch(this.selection);
	}

	// ---- selection
	/** Selects a feature over its whole range; `group` adds it to (or removes it from) the selection. */
	select(featureId, group = false) {
		if (featureId === null || featureId === undefined) {
			if (!group) this.selection = [];
		} else if (group) {
			this.selection = this.selection.includes(featureId) ? this.selection.filter((f) => f !== featureId) : [...this.selection, featureId];
		} else {
			this.selection = [featureId];
		}
		this.signals.selectionChanged.dispatch(this.selection);
	}

	/** A click: asks the server which feature the ray hits at the current frame. */
	async pick(ray, group = false) {
		const result = await this.api.pick(this.animationId, this.frame, ray, this.showBoundary);
		this.select(result.feature, group);
		return result;
	}

	// ---- clips, pastes: commands
	setClip(clip) {
		this.clip = clip;
		this.clips.set(clip.id, clip);
		this.signals.clipChanged.dispatch(clip);
	}

	/**
	 * Makes the clip a request answers the current clip. Until it answers, a paste or a placement
	 * waits for it, so Ctrl+C then Ctrl+V pastes the new clip however quickly they follow.
	 */
	async takeClip(request) {
		const pending = request.then((clip) => {
			this.setClip(clip);
			return clip;
		});
		this.clipInFlight = pending;
		try {
			return await pending;
		} finally {
			if (this.clipInFlight === pending) this.clipInFlight = null;
		}
	}

	/** Waits for a copy or cut in flight; its failure was reported where it was made. */
	async settleClip() {
		if (this.clipInFlight) await this.clipInFlight.catch(() => {});
	}

	async copy() {
		if (this.selection.length === 0) throw new Error('Nothing to copy: click a feature first.');
		await this.takeClip(this.api.createClip(this.animationId, this.selection, 'copy', this.representation));
		this.signals.status.dispatch(`Copied feature ${this.selection.join(', ')} (${this.clip.frames} frames).`);
	}

	async cut() {
		if (this.selection.length === 0) throw new Error('Nothing to cut: click a feature first.');
		await this.execute(new CutCommand(this, [...this.selection]));
	}

	/**
	 * Pastes the current clip with its first frame at the playhead, shifted sideways by a third of
	 * the clip's width so it does not land on its own source.
	 */
	async paste(fields = {}) {
		await this.settleClip();
		if (!this.clip) throw new Error('Nothing to paste: copy a feature or take one from the library first.');
		const c = this.clip;
		const width = c.bbox && c.bbox.min ? c.bbox.max[0] - c.bbox.min[0] : 0;
		const position = [c.anchor[0] + Math.max(width, 1e-3) * 0.75, c.anchor[1], c.anchor[2]];
		await this.execute(new AddPasteCommand(this, { clip: c.id, position, start_frame: this.frame, ...fields }));
	}

	/**
	 * Arms a placement: the next click on the surface pastes the current clip (or `clip`, made
	 * current) with its base on the clicked point, its first frame at the playhead.
	 */
	async armPlacement(clip = null) {
		if (clip) this.setClip(clip);
		else await this.settleClip();
		if (!this.clip) throw new Error('Nothing to place: copy a feature or take one from the library first.');
		this.placing = true;
		this.signals.status.dispatch(`Click the surface to place clip ${this.clip.name || this.clip.id} there (Escape cancels).`);
	}

	cancelPlacement() {
		if (!this.placing) return;
		this.placing = false;
		this.signals.status.dispatch('Placement cancelled.');
	}

	/** The armed placement's click: a point of the shown surface. */
	async placeAt(point) {
		this.placing = false;
		await this.paste({ position: point });
		this.signals.status.dispatch(`Placed clip ${this.clip.name || this.clip.id} at ${point.map((v) => v.toFixed(3)).join(', ')}.`);
	}

	async setPaste(pasteId, fields) {
		await this.execute(new SetPasteCommand(this, pasteId, fields));
	}

	async removePaste(pasteId) {
		await this.execute(new RemovePasteCommand(this, pasteId));
	}

	async execute(command) {
		await command.execute();
		this.lastCommand = command;
		await this.refreshPastes();
		await this.refreshHistory();
	}

	/**
	 * Undo and redo the animation's last change, whichever session made it (the server's history is
	 * shared), named after its entry in GET /history.
	 */
	async undo() {
		if (!this.serverHistory) await this.refreshHistory();
		const entry = this.serverHistory?.entries?.[this.serverHistory.position - 1];
		this.applyChange(await this.api.undo(this.animationId), entry ? `undo ${entry.description}` : 'undo');
		await this.refreshPastes();
		await this.refreshHistory();
	}

	async redo() {
		if (!this.serverHistory) await this.refreshHistory();
		const entry = this.serverHistory?.entries?.[this.serverHistory.position];
		this.applyChange(await this.api.redo(this.animationId), entry ? `redo ${entry.description}` : 'redo');
		await this.refreshPastes();
		await this.refreshHistory();
	}

	selectPaste(pasteId) {
		this.selectedPaste = pasteId;
		if (this.selectedKey && this.selectedKey.pasteId !== pasteId) this.selectKey(null);
		this.signals.pasteSelected.dispatch(pasteId);
	}

	// ---- keyframes: each change is one PATCH of the paste's `keys` (a SetPasteCommand)
	/** Keys `channel` of the paste at clip time t with `value`; `interpolation` changes the whole curve's. */
	async setKey(pasteId, channel, t, value, interpolation) {
		const paste = this.pasteById(pasteId);
		await this.setPaste(pasteId, { keys: { ...(paste.keys ?? {}), [channel]: setKey(paste.keys?.[channel], t, value, interpolation) } });
	}

	async deleteKey(pasteId, channel, t) {
		const paste = this.pasteById(pasteId);
		if (!hasKey(paste.keys?.[channel], t)) throw new Error(`The paste has no ${channel} key at clip time ${t}.`);
		if (this.selectedKey && this.selectedKey.pasteId === pasteId && this.selectedKey.channel === channel && this.selectedKey.t === t) this.selectKey(null);
		await this.setPaste(pasteId, { keys: { ...paste.keys, [channel]: removeKey(paste.keys[channel], t) } });
	}

	async setInterpolation(pasteId, channel, interpolation) {
		const paste = this.pasteById(pasteId);
		const curve = paste.keys?.[channel];
		if (!curve || curve.keys.length === 0) throw new Error(`The paste has no ${channel} keys to interpolate.`);
		await this.setPaste(pasteId, { keys: { ...paste.keys, [channel]: { ...curve, interpolation } } });
	}

	selectKey(key) {
		this.selectedKey = key;
		this.signals.keySelected.dispatch(key);
	}

	/** The delete shortcut: the selected key if there is one, else the selected paste. */
	async deleteSelected() {
		const key = this.selectedKey;
		if (key) return this.deleteKey(key.pasteId, key.channel, key.t);
		if (this.selectedPaste) return this.removePaste(this.selectedPaste);
		return undefined;
	}

	pasteById(pasteId) {
		const paste = this.pastes.find((p) => p.id === pasteId);
		if (!paste) throw new Error(`No paste '${pasteId}' on this animation.`);
		return paste;
	}

	async refreshPastes() {
		this.pastes = await this.api.pastes(this.animationId);
		for (const p of this.pastes) {
			if (!this.clips.has(p.clip)) {
				try {
					this.clips.set(p.clip, await this.api.getClip(p.clip));
				} catch {
					// A clip of another user: the paste is listed but cannot be previewed.
				}
			}
		}
		if (this.selectedPaste && !this.pastes.some((p) => p.id === this.selectedPaste)) this.selectPaste(null);
		const key = this.selectedKey;
		if (key && !hasKey(this.pastes.find((p) => p.id === key.pasteId)?.keys?.[key.channel], key.t)) this.selectKey(null);
		this.signals.pastesChanged.dispatch(this.pastes);
	}

	async refreshHistory() {
		this.serverHistory = await this.api.history(this.animationId);
		this.signals.historyChanged.dispatch(this.serverHistory);
	}

	/**
	 * A change of the animation (ours, or another session's from SSE): new revision, and the frames
	 * it touched (null: all of them) to refetch.
	 */
	applyChange(change, description = '') {
		if (!change || change.revision === undefined) return;
		if (change.revision < this.revision) return;
		this.revision = change.revision;
		this.signals.revisionChanged.dispatch({ revision: change.revision, frames: change.frames ?? null, description: change.description ?? description });
	}

	/** Another session's change arrived over SSE. */
	async remoteChange(change) {
		if (change.revision <= this.revision) return;
		this.applyChange(change);
		await this.attempt(async () => {
			if (change.description === 'detection' || /detect|paint/.test(change.description ?? '')) await this.refreshFeatures();
			await this.refreshPastes();
			await this.refreshHistory();
		});
	}

	// ---- export
	async exportFrames(request) {
		const accepted = await this.api.exportAnimation(this.animationId, request);
		const job = await this.api.followJob(accepted.job, (j) => this.progress('export', j), 'export');
		return job;
	}
}

/** The fields of the detection body (PUT refuses unknown ones). */
export function pickDetectionFields(d) {
	const out = {};
	for (const k of ['beta', 'gamma', 'lambda', 'threshold', 'morphology', 'aggregation']) if (d[k] !== undefined) out[k] = d[k];
	return out;
}

// Streams frames as Draco around the playhead (the plan comes from core/cacheSchedule.js): a
// bounded number of requests in flight, frames behind the playhead dropped and their geometries
// disposed, changed frames refetched when a revision announces them. While the playhead moves
// (playing, scrubbing) frames larger than `lodTriangles` come as the server's simplified proxies;
// the frame the playhead rests on is fetched again whole.

import * as THREE from 'three';
import { planCache, aheadForBudget, frameDetail, heldFrames } from './core/cacheSchedule.js';
import { parseAttributesHeader, dracoAttributeMaps, levelValues, FRAME_ATTRIBUTES, frameAttributes } from './core/attributes.js';
import { vertexColors } from './core/colormap.js';

export class FrameCache {
	/**
	 * @param {object} o
	 * @param {number} o.memoryBudgetBytes decoded frames held at most (about): sets the window ahead
	 * @param {number} o.behind frames kept behind the playhead for stepping back
	 * @param {number} o.maxInFlight frame requests at once
	 * @param {number} o.lodTriangles the proxies' triangle budget while the playhead moves (0: never)
	 */
	constructor(editor, dracoLoader, { memoryBudgetBytes = 512 * 2 ** 20, behind = 4, maxInFlight = 4, lodTriangles = 100000 } = {}) {
		this.editor = editor;
		this.draco = dracoLoader;
		this.memoryBudgetBytes = memoryBudgetBytes;
		this.ahead = 4;
		this.behind = behind;
		this.maxInFlight = maxInFlight;
		this.lodTriangles = lodTriangles;
		this.entries = new Map(); // t -> {geometry, revision, lod (0: full resolution), attributes (names)}
		this.inFlight = new Map(); // t -> AbortController
		this.stale = new Set(); // cached frames a newer revision changed: shown until refetched
		this.epoch = 0;
		this.stats = { fetched: 0, bytes: 0 }; // read by the benchmark

		const s = editor.signals;
		s.animationLoaded.add(() => this.reset());
		s.frameChanged.add(() => this.update());
		s.playStateChanged.add(() => this.update()); // a rest: the proxy at the playhead is fetched whole
		s.revisionChanged.add((change) => this.invalidate(change.frames));
		s.selectionChanged.add(() => this.recolorAll());
		s.featuresChanged.add(() => this.recolorAll());
		s.detectionChanged.add(() => this.recolorAll());
		s.detectionPreviewed.add((frames) => this.preview(frames));
		s.displayChanged.add(() => this.displayChanged());
	}

	reset() {
		this.ahead = aheadForBudget(this.editor.animation?.frame_info ?? [], this.memoryBudgetBytes);
		for (const c of this.inFlight.values()) c.abort();
		this.inFlight.clear();
		for (const e of this.entries.values()) e.geometry.dispose();
		this.entries.clear();
		this.stale.clear();
		this.epoch++;
		this.editor.signals.cacheChanged.dispatch();
		this.update();
	}

	/** The geometry to draw for frame t (a stale one while its refetch runs), or null. */
	geometry(t) {
		const e = this.entries.get(t);
		return e ? e.geometry : null;
	}

	has(t) {
		return this.entries.has(t) && !this.stale.has(t);
	}

	/** Whether frame t is held as a proxy (picking and painting wait for the whole frame). */
	isProxy(t) {
		return (this.entries.get(t)?.lod ?? 0) > 0;
	}

	/** Resolves once frame t is held whole (after the playhead has come to rest on it). */
	whole(t) {
		if (this.entries.has(t) && !this.isProxy(t)) return Promise.resolve();
		return new Promise((resolve) => {
			const stop = this.editor.signals.cacheChanged.add(() => {
				if (this.entries.has(t) && !this.isProxy(t)) {
					stop();
					resolve();
				}
			});
			this.update();
		});
	}

	/** Frames changed by a revision (null: all): refetched, the old ones drawn until then. */
	invalidate(frames) {
		const list = frames === null || frames === undefined ? [...this.entries.keys()] : frames;
		for (const t of list) if (this.entries.has(t)) this.stale.add(t);
		for (const [t, c] of this.inFlight) {
			if (frames && !frames.includes(t)) continue;
			c.abort();
			this.inFlight.delete(t);
		}
		this.editor.signals.cacheChanged.dispatch();
		this.update();
	}

	/**
	 * A detection's first frames, served while it runs: held ones are fetched again without the
	 * feature labels, which wait for the whole detection. Lacking them, they count as stale, so
	 * the labels come with the next fetch, which the server answers when the detection is done.
	 */
	preview(frames) {
		const shown = frameAttributes(this.editor.display, this.editor.detected).filter((name) => name !== 'feature');
		if (!shown.length) return;
		for (const t of frames) {
			if (!this.entries.has(t)) continue;
			this.inFlight.get(t)?.abort();
			this.fetch(t, shown);
		}
	}

	update() {
		const editor = this.editor;
		if (!editor.animationId || editor.frames === 0) return;
		const cached = heldFrames(this.entries, this.stale, editor.frame, editor.moving());
		const plan = planCache({
			playhead: editor.frame,
			frames: editor.frames,
			loop: editor.loop,
			ahead: this.ahead,
			behind: this.behind,
			maxInFlight: this.maxInFlight,
			cached,
			inFlight: this.inFlight.keys(),
		});
		for (const t of plan.drop) {
			if (t === editor.frame) continue;
			this.entries.get(t).geometry.dispose();
			this.entries.delete(t);
			this.stale.delete(t);
		}
		for (const t of plan.fetch) this.fetch(t);
		if (plan.drop.length) editor.signals.cacheChanged.dispatch();
	}

	/** Fetches frame t with the attributes `asked` for (by default those the display shows). */
	async fetch(t, asked = undefined) {
		const editor = this.editor;
		const controller = new AbortController();
		this.inFlight.set(t, controller);
		const epoch = this.epoch;
		const lod = frameDetail({ moving: editor.moving(), faces: editor.animation?.frame_info?.[t]?.faces ?? 0, lodTriangles: this.lodTriangles });
		try {
			const res = await this.request(t, controller.signal, lod, asked);
			const header = res.headers.get('X-Attributes') ?? '';
			const attributes = parseAttributesHeader(header).map((e) => e.name);
			const revision = Number(res.headers.get('X-Revision') ?? 0);
			const bytes = await res.arrayBuffer();
			// Counted first: decoding hands the buffer to a worker, which detaches it here.
			this.stats.bytes += bytes.byteLength;
			const geometry = await this.decode(bytes, header);
			this.stats.fetched++;
			if (controller.signal.aborted || epoch !== this.epoch) {
				geometry.dispose();
				return;
			}
			const old = this.entries.get(t);
			if (old) old.geometry.dispose();
			this.entries.set(t, { geometry, revision, lod: res.headers.get('X-Lod') ? lod : 0, attributes });
			this.stale.delete(t);
			// Asked for before the display came to show more: fetched again, drawn until then.
			if (frameAttributes(editor.display, editor.detected).some((name) => !attributes.includes(name))) this.stale.add(t);
			editor.signals.cacheChanged.dispatch(); // the viewport draws it if it is the current frame
		} catch (error) {
			if (error && error.name !== 'AbortError' && !controller.signal.aborted) editor.report(error);
		} finally {
			if (this.inFlight.get(t) === controller) this.inFlight.delete(t);
			if (epoch === this.epoch) this.update();
		}
	}

	/**
	 * The edited frame, with the detection's attributes the display shows once there is a
	 * detection (core/attributes.js, frameAttributes). The server
	 * computes them on the edited frame's own vertices (curvature and region of the edited
	 * surface, feature labels where the geometry is unchanged), so pasted and cut frames are
	 * drawn with the colour map and highlight too; a 409 here is an error like any other.
	 */
	request(t, signal, lod = 0, attributes = frameAttributes(this.editor.display, this.editor.detected)) {
		const editor = this.editor;
		return editor.api.frame(editor.animationId, t, attributes, { signal, lod });
	}

	/**
	 * A display change: held frames lacking an attribute it now shows are fetched again (drawn
	 * as they are until then); frames with attributes it no longer shows keep them.
	 */
	displayChanged() {
		const wanted = frameAttributes(this.editor.display, this.editor.detected);
		const lacking = [...this.entries].filter(([, e]) => wanted.some((name) => !e.attributes.includes(name))).map(([t]) => t);
		if (lacking.length) this.invalidate(lacking);
		this.recolorAll();
	}

	/** Draco bytes to a BufferGeometry with normals, the attributes and display colours. */
	async decode(bytes, header) {
		const entries = parseAttributesHeader(header);
		const { ids, types } = dracoAttributeMaps(entries);
		const geometry = await new Promise((resolve, reject) => {
			this.draco.decodeDracoFile(bytes, resolve, ids, types, THREE.LinearSRGBColorSpace, reject).catch(reject);
		});
		for (const e of entries) if (e.scale && geometry.getAttribute(e.name)) levelValues(geometry.getAttribute(e.name).array, e.scale);
		geometry.computeVertexNormals();
		const count = geometry.getAttribute('position').count;
		geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * count), 3));
		this.recolor(geometry);
		geometry.computeBoundingSphere();
		return geometry;
	}

	recolor(geometry) {
		const editor = this.editor;
		const arrays = {};
		for (const name of FRAME_ATTRIBUTES) {
			const a = geometry.getAttribute(name);
			if (a) arrays[name] = a.array;
		}
		const color = geometry.getAttribute('color');
		// The `feature` attribute holds each feature's `index` (the list is in salience order and
		// leaves the boundary out), the selection holds ids. Every part of a feature carries its
		// index, so all of them light up.
		const selected = new Set();
		editor.features.forEach((f, i) => editor.selection.includes(f.id) && selected.add(f.index ?? i));
		vertexColors(color.count, arrays, { ...editor.display, gamma: editor.detection.gamma, range: editor.colorRange, selected }, color.array);
		color.needsUpdate = true;
	}

	recolorAll() {
		for (const e of this.entries.values()) this.recolor(e.geometry);
		this.editor.signals.renderRequested.dispatch();
	}
}

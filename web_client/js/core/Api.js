// The one module that talks to stsculpt-server (proto/openapi.yaml). Every failure becomes an
// ApiError whose message is already in words for the user. No DOM: `fetch` and `EventSource` are
// passed in, so node's test runner drives it with fakes.

import { problemToWords, networkErrorToWords } from './problem.js';

export class ApiError extends Error {
	constructor(status, problem, words) {
		super(words);
		this.status = status;
		this.problem = problem;
	}
}

export class Api {
	/**
	 * @param {object} o
	 * @param {string} o.base origin, '' for the page's own
	 * @param {string} o.token bearer token
	 * @param {Function} [o.fetch] fetch implementation
	 * @param {Function} [o.EventSource] EventSource constructor
	 */
	constructor({ base = '', token = '', fetch: fetchImpl = globalThis.fetch?.bind(globalThis), EventSource: es = globalThis.EventSource } = {}) {
		this.base = base;
		this.token = token;
		this.fetchImpl = fetchImpl;
		this.EventSourceImpl = es;
	}

	url(path, query = {}) {
		const params = new URLSearchParams();
		for (const [k, v] of Object.entries(query)) if (v !== undefined && v !== null && v !== '') params.set(k, String(v));
		const q = params.toString();
		return `${this.base}/api/v1${path}${q ? `?${q}` : ''}`;
	}

	/** A URL that carries the token itself (for <img>, EventSource and downloads). */
	authedUrl(path, query = {}) {
		return this.url(path, { ...query, token: this.token });
	}

	/**
	 * One request. Resolves to the parsed JSON (or the Response for `raw`), null for 204.
	 * @throws {ApiError} with the problem in words.
	 */
	async request(method, path, { body, query, action = '', raw = false, headers = {}, signal } = {}) {
		const init = { method, headers: { Authorization: `Bearer ${this.token}`, ...headers }, signal };
		if (body instanceof ArrayBuffer || ArrayBuffer.isView(body) || (typeof Blob !== 'undefined' && body instanceof Blob)) {
			init.body = body;
			init.headers['Content-Type'] = 'application/octet-stream';
		} else if (body !== undefined) {
			init.body = JSON.stringify(body);
			init.headers['Content-Type'] = 'application/json';
		}
		let res;
		try {
			res = await this.fetchImpl(this.url(path, query), init);
		} catch (error) {
			if (error && error.name === 'AbortError') throw error;
			throw new ApiError(0, null, networkErrorToWords(action, error));
		}
		if (!res.ok && res.status !== 304) {
			let problem = null;
			try {
				problem = await res.json();
			} catch {
				problem = null;
			}
			throw new ApiError(res.status, problem, problemToWords(res.status, problem, action));
		}
		if (raw) return res;
		if (res.status === 204) return null;
		return res.json();
	}

	get(path, o) { return this.request('GET', path, o); }
	post(path, body, o = {}) { return this.request('POST', path, { ...o, body }); }
	put(path, body, o = {}) { return this.request('PUT', path, { ...o, body }); }
	patch(path, body, o = {}) { return this.request('PATCH', path, { ...o, body }); }
	del(path, o) { return this.request('DELETE', path, o); }

	// ---- routes, by name (one place that knows the paths)
	me() { return this.get('/me', { action: 'sign in' }); }
	listAnimations() { return this.get('/animations', { action: 'list the animations' }); }
	getAnimation(id) { return this.get(`/animations/${id}`, { action: 'open the animation' }); }
	loadAnimation(source, name) { return this.post('/animations', name ? { source, name } : { source }, { action: `load '${source}'` }); }
	job(id) { return this.get(`/jobs/${id}`, { action: 'follow the job' }); }

	/**
	 * The raw Draco response of frame t with the attributes (the caller reads X-Attributes); with
	 * `lod`, a proxy of at most that many triangles (X-Lod says when one was sent).
	 */
	frame(id, t, attributes, { edited = true, signal, lod = 0 } = {}) {
		return this.request('GET', `/animations/${id}/frames/${t}`, {
			query: { edited: edited ? 1 : 0, attributes: attributes.join(','), ...(lod > 0 ? { lod } : {}) },
			headers: { Accept: 'application/vnd.google.draco' },
			action: `load frame ${t}`,
			raw: true,
			signal,
		});
	}

	getDetection(id) { return this.get(`/animations/${id}/detection`, { action: 'read the detection' }); }
	/** With a playhead, the frames around it are computed first and served before the job ends. */
	putDetection(id, parameters, playhead) {
		return this.put(`/animations/${id}/detection`, parameters, { action: 'detect features', query: playhead === undefined ? undefined : { playhead } });
	}
	paint(id, stroke) { return this.post(`/animations/${id}/paint`, stroke, { action: 'paint' }); }
	/** Most salient first; noise included (the list folds it), the boundary only when asked for. */
	features(id, includeBoundary = false) {
		return this.get(`/animations/${id}/features?include_noise=1${includeBoundary ? '&include_boundary=1' : ''}`, { action: 'list the features' });
	}
	pick(id, frame, ray, includeBoundary = false) {
		return this.post(`/animations/${id}/pick`, { frame, ray, include_boundary: includeBoundary }, { action: 'pick a feature' });
	}

	createClip(animation, features, mode, representation = 'auto') {
		return this.post('/clips', { animation, features, mode, representation }, { action: mode === 'cut' ? 'cut' : 'copy' });
	}
	getClip(id) { return this.get(`/clips/${id}`, { action: 'read the clip' }); }
	importClip(bytes) { return this.post('/clips/import', bytes, { action: 'import the feature file' }); }

	pastes(id) { return this.get(`/animations/${id}/pastes`, { action: 'list the pastes' }); }
	createPaste(id, fields) { return this.post(`/animations/${id}/pastes`, fields, { action: 'paste' }); }
	patchPaste(id, pid, fields) { return this.patch(`/animations/${id}/pastes/${pid}`, fields, { action: 'change the paste' }); }
	deletePaste(id, pid) { return this.del(`/animations/${id}/pastes/${pid}`, { action: 'remove the paste' }); }
	undo(id) { return this.post(`/animations/${id}/undo`, undefined, { action: 'undo' }); }
	redo(id) { return this.post(`/animations/${id}/redo`, undefined, { action: 'redo' }); }
	history(id) { return this.get(`/animations/${id}/history`, { action: 'read the history' }); }

	exportAnimation(id, request) { return this.post(`/animations/${id}/export`, request, { action: 'export' }); }

	library(q = '', tag = '') { return this.get('/library', { query: { q, tag }, action: 'search the library' }); }
	addToLibrary(item) { return this.post('/library', item, { action: 'save to the library' }); }
	updateLibraryItem(id, fields) { return this.patch(`/library/${id}`, fields, { action: 'change the library item' }); }
	deleteLibraryItem(id) { return this.del(`/library/${id}`, { action: 'delete the library item' }); }
	clipFromLibrary(id) { return this.post(`/library/${id}/clip`, undefined, { action: 'take the clip from the library' }); }

	/** An EventSource on an SSE route (the token as ?token=, EventSource cannot set headers). */
	events(path) {
		return new this.EventSourceImpl(this.authedUrl(path));
	}

	/**
	 * Follows a job until it ends, calling onProgress(job) on each event.
	 * @returns {Promise<object>} the final job when done.
	 * @throws {ApiError} when it failed or was cancelled.
	 */
	followJob(jobId, onProgress = () => {}, action = 'finish the job') {
		return new Promise((resolve, reject) => {
			const source = this.events(`/jobs/${jobId}/events`);
			const finish = (job) => {
				source.close();
				onProgress(job);
				if (job.state === 'done') resolve(job);
				else reject(new ApiError(409, null, `Could not ${action}: the job ${job.state}${job.error ? ` (${job.error})` : ''}.`));
			};
			source.addEventListener('progress', (e) => onProgress(JSON.parse(e.data)));
			source.addEventListener('end', (e) => finish(JSON.parse(e.data)));
			source.onerror = () => {
				// The stream closes after `end`; a drop before it falls back to one poll.
				source.close();
				this.job(jobId).then((job) => (['queued', 'running'].includes(job.state) ? this.followJob(jobId, onProgress, action).then(resolve, reject) : finish(job)), reject);
			};
		});
	}
}

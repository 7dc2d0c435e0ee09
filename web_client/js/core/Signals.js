// The one event hub every panel talks through (as the three.js editor's signals): a panel never
// calls another panel; it dispatches a signal and whoever cares listens. Pure: no DOM.

/** A named set of listeners. */
export class Signal {
	constructor() {
		this.listeners = new Set();
	}

	/** Adds a listener; returns a function that removes it again. */
	add(listener) {
		this.listeners.add(listener);
		return () => this.listeners.delete(listener);
	}

	/** Calls every listener with the arguments; one that throws does not stop the others. */
	dispatch(...args) {
		for (const listener of [...this.listeners]) {
			try {
				listener(...args);
			} catch (error) {
				console.error('signal listener failed', error);
			}
		}
	}
}

/** The editor's signals, by name; `hub.fooChanged.dispatch(...)`. */
export function createSignals(names) {
	const hub = {};
	for (const name of names) hub[name] = new Signal();
	return hub;
}

export const SIGNAL_NAMES = [
	'animationLoaded', // (animation)
	'frameChanged', // (t)
	'frameDrawn', // (t)
	'playStateChanged', // (playing)
	'cacheChanged', // ()
	'revisionChanged', // ({revision, frames, description})
	'detectionChanged', // (parameters)
	'detectionPreviewed', // (frames: served with the new parameters while the detection runs)
	'featuresChanged', // (features)
	'selectionChanged', // (featureIds)
	'displayChanged', // (display settings)
	'clipChanged', // (clip)
	'pastesChanged', // (pastes)
	'pasteSelected', // (pasteId | null)
	'keySelected', // ({pasteId, channel, t} | null)
	'historyChanged', // (history)
	'jobProgress', // ({label, progress, state})
	'error', // (message in words)
	'status', // (message)
	'renderRequested', // ()
];

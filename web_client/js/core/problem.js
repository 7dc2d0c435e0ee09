// problem+json (RFC 9457) to a sentence a user can act on. Pure: no DOM.

const STATUS_WORDS = {
	400: 'The request was not valid',
	401: 'The token is missing or not valid: enter a valid token',
	403: 'You may not do this (it belongs to another user, or needs the admin)',
	404: 'Not found',
	409: 'Not possible right now',
	413: 'The file is too large for the server',
	500: 'The server failed',
	503: 'The server is busy or stopping',
};

/**
 * Turns an error response into words.
 * @param {number} status HTTP status.
 * @param {object|null} problem the parsed problem+json body, or null when there was none.
 * @param {string} action what the user was doing ("paste", "load frame 3"), or ''.
 * @returns {string} e.g. "Could not paste: not possible right now (nothing to undo)."
 */
export function problemToWords(status, problem, action = '') {
	const base = STATUS_WORDS[status] ?? (status >= 500 ? 'The server failed' : `The request failed (HTTP ${status})`);
	const detail = problem && typeof problem.detail === 'string' && problem.detail.trim() !== '' ? problem.detail.trim() : '';
	let words = action ? `Could not ${action}: ${lowerFirst(base)}` : base;
	if (detail) words += ` (${detail.replace(/\.$/, '')})`;
	return words + '.';
}

/** Words for a failure that never reached the server (network down, server stopped). */
export function networkErrorToWords(action, error) {
	const what = action ? `Could not ${action}` : 'The request failed';
	return `${what}: the server cannot be reached (${error && error.message ? error.message : 'network error'}).`;
}

function lowerFirst(text) {
	return text.charAt(0).toLowerCase() + text.slice(1);
}

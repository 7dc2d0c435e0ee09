import { test } from 'node:test';
import assert from 'node:assert/strict';
import { problemToWords, networkErrorToWords } from '../../web_client/js/core/problem.js';
import { actionFor, chordOf, SHORTCUTS } from '../../web_client/js/core/keymap.js';
import { parseAttributesHeader, dracoAttributeMaps, frameAttributes, levelValues, FRAME_ATTRIBUTES } from '../../web_client/js/core/attributes.js';

test('a problem becomes a sentence with the action and the detail', () => {
	assert.equal(problemToWords(409, { type: 'about:blank', title: 'Conflict', status: 409, detail: 'nothing to undo' }, 'undo'),
		'Could not undo: not possible right now (nothing to undo).');
	assert.equal(problemToWords(401, null), 'The token is missing or not valid: enter a valid token.');
	assert.equal(problemToWords(418, { detail: '' }, 'brew'), 'Could not brew: the request failed (HTTP 418).');
	assert.match(networkErrorToWords('paste', new Error('Failed to fetch')), /^Could not paste: the server cannot be reached/);
});

test('the keyboard map covers the shortcuts of the issue', () => {
	const key = (k, mods = {}) => actionFor({ key: k, ctrlKey: false, metaKey: false, shiftKey: false, ...mods });
	assert.equal(key(' '), 'togglePlay');
	assert.equal(key('ArrowLeft'), 'stepBack');
	assert.equal(key('ArrowRight'), 'stepForward');
	assert.equal(key('z', { ctrlKey: true }), 'undo');
	assert.equal(key('Z', { ctrlKey: true, shiftKey: true }), 'redo');
	assert.equal(key('z', { metaKey: true }), 'undo', 'Cmd on a Mac');
	assert.equal(key('c', { ctrlKey: true }), 'copy');
	assert.equal(key('x', { ctrlKey: true }), 'cut');
	assert.equal(key('v', { ctrlKey: true }), 'paste');
	assert.equal(key('Delete'), 'delete');
	assert.equal(key('?', { shiftKey: true }), 'help', 'shift is part of "?" itself');
	assert.equal(key('q'), null);
	assert.equal(chordOf({ key: 'ArrowLeft', shiftKey: true }), 'Shift+Left');
	for (const s of SHORTCUTS) assert.ok(s.describe.length > 0);
});

test('X-Attributes entries follow the position as unique ids 1, 2, 3', () => {
	const e = parseAttributesHeader('curvature:1:float32q10,region:1:float32q10,feature:1:float32');
	assert.deepEqual(e.map((a) => [a.name, a.uniqueId, a.encoding]), [['curvature', 1, 'float32q10'], ['region', 2, 'float32q10'], ['feature', 3, 'float32']]);
	assert.deepEqual(dracoAttributeMaps(e).ids, { position: 0, curvature: 1, region: 2, feature: 3 });
	assert.deepEqual(parseAttributesHeader(''), []);
	assert.throws(() => parseAttributesHeader('curvature:x:float32'), /curvature:x:float32/);
	assert.throws(() => parseAttributesHeader('curvature:1:int8'), /int8/);
	assert.deepEqual(parseAttributesHeader('curvature:1:float32q8,region:1:uint8,feature:1:int16,big:1:int32').map((a) => a.encoding), ['float32q8', 'uint8', 'int16', 'int32']);
	assert.deepEqual(dracoAttributeMaps(parseAttributesHeader('region:1:uint8')).types, { position: 'Float32Array', region: 'Float32Array' });
});

test('curvature levels map back through the knots of their scale', () => {
	const [e] = parseAttributesHeader('curvature:1:levels3/0=-2/2=0/7=10');
	assert.deepEqual(e.scale, { levels: [0, 2, 7], values: [-2, 0, 10] });
	// Level 1 is half-way to the knot at 2, level 4.5 half-way from 2 to 7; outside, the ends.
	assert.deepEqual([...levelValues(new Float32Array([0, 1, 2, 4.5, 7, 9, -1]), e.scale)], [-2, -1, 0, 5, 10, 10, -2]);
	for (const bad of [
		'curvature:1:levels3/0=-2/6=10', // the last knot is not 2^3 - 1
		'curvature:1:levels3/1=-2/7=10', // the first is not 0
		'curvature:1:levels3/0=2/7=-10', // values decrease
		'curvature:1:levels3/0=-2/0=0/7=10', // levels repeat
		'curvature:1:levels3/0=-2', // one knot
		'curvature:1:levels3/0=-2/7=x',
		'curvature:1:levels3/0=-2=1/7=10',
		'curvature:3:levels3/0=-2/7=10', // several components
		'curvature:1:levels16/0=-2/65535=10',
	])
		assert.throws(() => parseAttributesHeader(bad), /knots|is not/, bad);
});

test('a frame asks only for the attributes the display shows: curvature only under a colour map', () => {
	const display = (mode, showRegion) => ({ mode, showRegion });
	assert.deepEqual(frameAttributes(display('curvature', true), false), [], 'nothing before a detection');
	assert.deepEqual(frameAttributes(display('curvature', true), true), ['curvature', 'region', 'feature']);
	assert.deepEqual(frameAttributes(display('magnitude', false), true), ['curvature', 'feature']);
	assert.deepEqual(frameAttributes(display('plain', true), true), ['region', 'feature']);
	assert.deepEqual(frameAttributes(display('plain', false), true), ['feature'], 'the selection highlight always');
	for (const mode of ['curvature', 'magnitude', 'plain'])
		for (const shown of [true, false]) {
			const names = frameAttributes(display(mode, shown), true);
			assert.deepEqual(names, FRAME_ATTRIBUTES.filter((n) => names.includes(n)), 'in the order the editor draws them');
		}
});

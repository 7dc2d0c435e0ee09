// Keyboard shortcuts: one table, used both to dispatch key presses and to list them in the help
// overlay. Pure: no DOM (it reads plain {key, ctrlKey, metaKey, shiftKey} objects).

export const SHORTCUTS = [
	{ action: 'togglePlay', keys: 'Space', describe: 'play or pause' },
	{ action: 'stepBack', keys: 'Left', describe: 'previous frame' },
	{ action: 'stepForward', keys: 'Right', describe: 'next frame' },
	{ action: 'firstFrame', keys: 'Home', describe: 'first frame' },
	{ action: 'lastFrame', keys: 'End', describe: 'last frame' },
	{ action: 'undo', keys: 'Ctrl+Z', describe: 'undo' },
	{ action: 'redo', keys: 'Ctrl+Shift+Z', describe: 'redo' },
	{ action: 'redo', keys: 'Ctrl+Y', describe: 'redo' },
	{ action: 'copy', keys: 'Ctrl+C', describe: 'copy the selected features' },
	{ action: 'cut', keys: 'Ctrl+X', describe: 'cut the selected features' },
	{ action: 'paste', keys: 'Ctrl+V', describe: 'paste the clip at the playhead' },
	{ action: 'delete', keys: 'Delete', describe: 'remove the selected key, else the selected paste' },
	{ action: 'gizmoTranslate', keys: 'W', describe: 'gizmo: move' },
	{ action: 'gizmoRotate', keys: 'E', describe: 'gizmo: rotate' },
	{ action: 'gizmoScale', keys: 'R', describe: 'gizmo: scale' },
	{ action: 'frameAll', keys: 'F', describe: 'frame the animation' },
	{ action: 'deselect', keys: 'Escape', describe: 'clear the selection' },
	{ action: 'help', keys: '?', describe: 'show or hide this help' },
];

const KEY_NAMES = { ' ': 'Space', ArrowLeft: 'Left', ArrowRight: 'Right', Del: 'Delete', Esc: 'Escape' };

/** The canonical chord of a key event: modifiers in the order Ctrl, Shift, then the key. */
export function chordOf(event) {
	let key = KEY_NAMES[event.key] ?? event.key;
	if (key.length === 1) key = key.toUpperCase();
	const parts = [];
	if (event.ctrlKey || event.metaKey) parts.push('Ctrl');
	// Shift is part of a chord only with Ctrl or for non-printing keys: "?" already is Shift+/.
	if (event.shiftKey && (parts.length > 0 || key.length > 1)) parts.push('Shift');
	parts.push(key);
	return parts.join('+');
}

/** The action bound to a key event, or null. Backspace also deletes (Mac keyboards). */
export function actionFor(event) {
	const chord = chordOf(event);
	if (chord === 'Backspace') return 'delete';
	const hit = SHORTCUTS.find((s) => s.keys === chord);
	return hit ? hit.action : null;
}

// Play, pause, scrub, step, loop, fps; the playhead, the cached frames, the features as bars, and
// below them the pastes as bars (fades as ramps, the selected one highlighted) with their keys as marks.

import { el, button, numberField } from './ui.js';
import { advanceClock, frameAtX, xOfFrame, layoutBars, layoutPasteBars } from '../core/timeline.js';
import { keyMarks } from '../core/trajectory.js';

const KEY_COLOURS = { position: '#ffd24d', rotation: '#ff6b6b', scale: '#6bb8ff', weight: '#c58cff' };

export function Timeline(editor, cache) {
	const playButton = button('▶', () => editor.setPlaying(!editor.playing), { id: 'play', title: 'play or pause (space)' });
	const label = el('span', { id: 'frame-label', text: '0 / 0' });
	const loop = el('input', { type: 'checkbox', id: 'loop', checked: true, onchange: () => (editor.loop = loop.checked) });
	const fps = numberField('fps', { value: editor.fps, min: 1, step: 1, id: 'fps' }, (v) => (editor.fps = Math.max(1, v)));
	const track = el('canvas', { id: 'track', height: 96 });
	const dom = el('div', { id: 'timeline' }, [
		el('div', { class: 'controls' }, [
			button('|◀', () => editor.setFrame(0), { title: 'first frame (home)' }),
			button('◀', () => editor.step(-1), { title: 'previous frame (left)' }),
			playButton,
			button('▶|', () => editor.step(1), { title: 'next frame (right)' }),
			label,
			el('label', { class: 'row' }, [loop, el('span', { text: 'loop' })]),
			fps,
		]),
		track,
	]);

	// ---- playback clock: the playhead waits for a frame that is not decoded yet rather than skip it
	let last = 0;
	let carry = 0;
	function tick(now) {
		if (!editor.playing) return;
		const { steps, carryMs } = advanceClock(now - last, carry, editor.fps);
		last = now;
		carry = carryMs;
		if (steps > 0) {
			const next = editor.frame + 1;
			if (!editor.loop && next >= editor.frames) {
				editor.setPlaying(false);
				return;
			}
			const target = next % editor.frames;
			if (cache.has(target)) editor.setFrame(target);
			else carry = 0;
		}
		requestAnimationFrame(tick);
	}
	editor.signals.playStateChanged.add((playing) => {
		playButton.textContent = playing ? '⏸' : '▶';
		if (playing) {
			last = performance.now();
			carry = 0;
			requestAnimationFrame(tick);
		}
	});

	// ---- scrub
	let scrubbing = false;
	const scrubTo = (e) => {
		const rect = track.getBoundingClientRect();
		editor.setFrame(frameAtX(e.clientX - rect.left, rect.width, editor.frames));
	};
	track.addEventListener('pointerdown', (e) => {
		// A key mark (the one drawn on top): selects that key (delete then removes it) and moves the playhead to it.
		const rect = track.getBoundingClientRect();
		const mark = drawnMarks.findLast((m) => Math.abs(e.clientX - rect.left - m.x) <= 4 && e.clientY - rect.top >= m.top && e.clientY - rect.top <= m.bottom);
		if (mark) {
			editor.selectKey(mark.key);
			editor.setFrame(mark.frame);
			return;
		}
		scrubbing = true;
		editor.setScrubbing(true);
		track.setPointerCapture(e.pointerId);
		scrubTo(e);
	});
	track.addEventListener('pointermove', (e) => scrubbing && scrubTo(e));
	const endScrub = () => {
		scrubbing = false;
		editor.setScrubbing(false);
	};
	track.addEventListener('pointerup', endScrub);
	track.addEventListener('pointercancel', endScrub);

	function draw() {
		const frames = editor.frames;
		label.textContent = `${editor.frame} / ${Math.max(0, frames - 1)}`;
		const w = (track.width = Math.max(1, track.clientWidth));
		const h = track.height;
		const g = track.getContext('2d');
		g.fillStyle = '#20242c';
		g.fillRect(0, 0, w, h);
		if (frames === 0) return;
		const cell = w / frames;
		// cached frames
		for (let t = 0; t < frames; ++t) {
			g.fillStyle = cache.has(t) ? '#3d6b4a' : cache.inFlight.has(t) ? '#6b6b3d' : '#2c313b';
			g.fillRect(xOfFrame(t, w, frames) + 0.5, 2, Math.max(1, cell - 1), 6);
		}
		// feature bars in the upper band, paste bars in the lower one
		const band = (h - 16) / 2;
		const bars = layoutBars(editor.features);
		const rowH = Math.max(3, Math.min(8, band / Math.max(1, bars.rows)));
		for (const b of bars) {
			g.fillStyle = editor.selection.includes(b.id) ? '#f226f2' : '#ff8c00';
			g.fillRect(xOfFrame(b.start, w, frames), 12 + b.row * rowH, (b.end - b.start + 1) * cell, rowH - 1);
		}
		drawPastes(g, w, frames, cell, 16 + band, band);
		// playhead
		g.fillStyle = '#ffffff';
		g.fillRect(xOfFrame(editor.frame, w, frames) + cell / 2 - 1, 0, 2, h);
	}

	/** Each paste's span; a fade is a ramp from the bar's foot; key marks on top, the selected key in white. */
	let drawnMarks = []; // where the key marks were last drawn, in canvas pixels, for clicks
	function drawPastes(g, w, frames, cell, top, band) {
		drawnMarks = [];
		const bars = layoutPasteBars(editor.pastes, (p) => editor.clips.get(p.clip)?.frames);
		const rowH = Math.max(4, Math.min(12, band / Math.max(1, bars.rows)));
		const chosen = editor.selectedKey;
		bars.forEach((b, i) => {
			const paste = editor.pastes[i];
			const x0 = xOfFrame(b.start, w, frames);
			const x1 = xOfFrame(b.end + 1, w, frames);
			const y = top + b.row * rowH;
			const inX = (b.fadeIn / frames) * w;
			const outX = (b.fadeOut / frames) * w;
			g.fillStyle = b.id === editor.selectedPaste ? '#7fff7f' : '#3f8f9f';
			g.beginPath();
			g.moveTo(x0, y + rowH - 1);
			g.lineTo(x0 + inX, y);
			g.lineTo(x1 - outX, y);
			g.lineTo(x1, y + rowH - 1);
			g.closePath();
			g.fill();
			for (const m of keyMarks(paste)) {
				const isChosen = chosen && chosen.pasteId === paste.id && chosen.channel === m.channel && chosen.t === m.t;
				g.fillStyle = isChosen ? '#ffffff' : KEY_COLOURS[m.channel];
				const x = xOfFrame(m.frame, w, frames) + cell / 2;
				g.fillRect(x - 1.5, y, 3, rowH - 1);
				drawnMarks.push({ x, top: y, bottom: y + rowH, frame: Math.round(m.frame), key: { pasteId: paste.id, channel: m.channel, t: m.t } });
			}
		});
	}

	let queued = false;
	const redraw = () => {
		if (queued) return;
		queued = true;
		requestAnimationFrame(() => {
			queued = false;
			draw();
		});
	};
	for (const name of ['frameChanged', 'cacheChanged', 'featuresChanged', 'selectionChanged', 'animationLoaded', 'pastesChanged', 'pasteSelected', 'keySelected']) editor.signals[name].add(redraw);
	new ResizeObserver(redraw).observe(track);
	return { dom };
}

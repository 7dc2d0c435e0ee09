// Trajectory editing in the viewport: with "edit the trajectory" on, any point of the selected
// paste's path (one per clip frame) can be grabbed and dragged in the camera-facing plane through
// it, as the three.js editor drags objects without a gizmo axis. The path follows the pointer as a
// preview; the drop is one PATCH of the paste's trajectory (one SetPasteCommand, one undo step).
// Pointer events are taken in the capture phase on the viewport element, before the orbit
// controls, the gizmo and the click-to-pick handler on the canvas, and kept from them while a
// point is held.

import * as THREE from 'three';
import { trajectoryPath, movePathPoint, pathPointUnder, clipTimeAt } from '../core/trajectory.js';

/** Pixels from a path point within which the pointer grabs it. */
const GRAB_RADIUS = 8;

/**
 * @param {object} o
 * @param {object} o.editor the Editor
 * @param {object} o.tools the shared tool state (`trajectory` switches this on)
 * @param {HTMLElement} o.dom the viewport element (listened to in the capture phase)
 * @param {THREE.Camera} o.camera
 * @param {THREE.Scene} o.scene the marker of the held point is added to it
 * @param {object} o.gizmo the TransformControls: a pointer on one of its handles is left to it
 * @param {object} o.orbit the OrbitControls, off while a point is held
 * @param {(e:PointerEvent) => THREE.Raycaster} o.rayAt
 * @param {(point:number[]) => {x:number,y:number}} o.screenOf window pixel of a world point
 * @param {(paste:object, clip:object, trajectory:object) => void} o.drawPath redraws the path
 * @param {() => void} o.render
 */
export function TrajectoryDrag({ editor, tools, dom, camera, scene, gizmo, orbit, rayAt, screenOf, drawPath, render }) {
	const marker = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: 0xffd24d, size: 11, sizeAttenuation: false }));
	marker.frustumCulled = false;
	marker.visible = false;
	scene.add(marker);

	let held = null; // {paste, clip, k, plane, grabOffset, trajectory}

	/** The selected paste's path on screen, or null when trajectory editing does not apply. */
	function screenPath() {
		if (!tools.trajectory) return null;
		const paste = editor.pastes.find((p) => p.id === editor.selectedPaste);
		const clip = paste ? editor.clips.get(paste.clip) : null;
		if (!clip) return null;
		const path = trajectoryPath(paste, clip.frames);
		const playhead = Math.min(clip.frames - 1, Math.max(0, Math.round(clipTimeAt(paste, editor.frame))));
		return { paste, clip, path, playhead, screen: path.map((p) => screenOf(p.point)) };
	}

	const under = (on, e) => pathPointUnder(on.screen, e.clientX, e.clientY, GRAB_RADIUS, on.playhead);

	function showMarker(point) {
		marker.geometry.setFromPoints([new THREE.Vector3().fromArray(point)]);
		marker.visible = true;
	}

	function planeHit(e) {
		return rayAt(e).ray.intersectPlane(held.plane, new THREE.Vector3());
	}

	dom.addEventListener('pointerdown', (e) => {
		if (e.button !== 0 || gizmo.axis !== null) return;
		const on = screenPath();
		if (!on) return;
		const k = under(on, e);
		if (k < 0) return;
		e.stopPropagation();
		// Moves and the release outside the canvas still come here.
		if (e.target.setPointerCapture) e.target.setPointerCapture(e.pointerId);
		const point = new THREE.Vector3().fromArray(on.path[k].point);
		const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(camera.getWorldDirection(new THREE.Vector3()), point);
		held = { paste: on.paste, clip: on.clip, k, plane, grabOffset: new THREE.Vector3(), trajectory: null };
		const hit = planeHit(e);
		if (hit) held.grabOffset.subVectors(point, hit);
		orbit.enabled = false;
		showMarker(on.path[k].point);
		render();
	}, true);

	dom.addEventListener('pointermove', (e) => {
		if (!held) {
			const on = screenPath();
			dom.style.cursor = on && gizmo.axis === null && under(on, e) >= 0 ? 'grab' : '';
			return;
		}
		e.stopPropagation();
		const hit = planeHit(e);
		if (!hit) return;
		const point = hit.add(held.grabOffset).toArray();
		held.trajectory = movePathPoint(held.paste, held.clip.frames, held.k, point);
		drawPath(held.paste, held.clip, held.trajectory);
		showMarker(point);
		render();
	}, true);

	const drop = (e) => {
		if (!held) return;
		e.stopPropagation();
		const { paste, trajectory } = held;
		held = null;
		orbit.enabled = true;
		marker.visible = false;
		render();
		// A press without a move changes nothing: no PATCH, no undo step.
		if (trajectory) editor.attempt(() => editor.setPaste(paste.id, { trajectory }));
	};
	dom.addEventListener('pointerup', drop, true);
	dom.addEventListener('pointercancel', drop, true);

	return {
		/** The selected paste's path points in window pixels, index = clip frame (for the test hook). */
		pathScreenPoints: () => screenPath()?.screen ?? [],
	};
}

// The 3D view: the current frame's mesh, orbit/pan/zoom, lights that show the liquid's shape,
// clicks that pick features (or paint), the paste gizmo and the trajectory path. Renders on
// demand: only when a signal asks for it. On a software rasteriser it also keeps a flipbook
// (Flipbook): what it drew of each frame while playing is shown again on the next pass, until
// anything but the frame changes (camera, colours, overlays, size), which drops the images.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TransformControls } from 'three/addons/controls/TransformControls.js';
import { trajectoryPath, clipTimeAt, movePathPoint, trajectoryOffset, shownClipTime, keyedValue, isKeyed } from '../core/trajectory.js';
import { TrajectoryDrag } from './TrajectoryDrag.js';
import { isSoftwareRenderer, viewStamp } from '../core/frameImages.js';
import { Flipbook } from '../Flipbook.js';

// Flipbook memory (48 frames of a 940 x 673 canvas take 121 MB): frames past it are drawn live.
const FLIPBOOK_BUDGET_BYTES = 192 * 2 ** 20;

/** The paste channel each gizmo mode changes. */
const GIZMO_CHANNEL = { translate: 'position', rotate: 'rotation', scale: 'scale' };

export function Viewport(editor, cache, tools) {
	const dom = document.createElement('div');
	dom.id = 'viewport';

	// No MSAA: without a GPU (SwiftShader) it costs more than the rest of the frame. The drawing
	// buffer is kept so that tests can read back what was drawn.
	const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
	renderer.setPixelRatio(1);
	renderer.setClearColor(0x1b1f27);
	dom.appendChild(renderer.domElement);
	const gl = renderer.getContext();
	const rendererInfo = gl.getExtension('WEBGL_debug_renderer_info');
	const rendererName = String(gl.getParameter(rendererInfo ? rendererInfo.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
	// On a GPU a frame draws in about a millisecond: no images are kept there.
	const flipbook = isSoftwareRenderer(rendererName) ? new Flipbook(renderer, FLIPBOOK_BUDGET_BYTES) : null;
	let images = flipbook;

	const scene = new THREE.Scene();
	const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 1000);
	camera.up.set(0, 0, 1); // simulations are z-up
	camera.position.set(2, -3, 2);

	// A sky/ground hemisphere for the body, a key light for the highlights that show the
	// curvature of the surface, a rim light from behind for the silhouettes of splashes.
	scene.add(new THREE.HemisphereLight(0xdfeaff, 0x303844, 1.3));
	const key = new THREE.DirectionalLight(0xffffff, 2.2);
	const rim = new THREE.DirectionalLight(0x9fc4ff, 1.2);
	scene.add(key, key.target, rim, rim.target);

	// Phong's sharp highlights show the liquid's curvature; it is cheaper than the standard
	// (physically based) material on a software rasteriser.
	const material = new THREE.MeshPhongMaterial({ vertexColors: true, specular: 0x666666, shininess: 60, side: THREE.DoubleSide });
	const mesh = new THREE.Mesh(new THREE.BufferGeometry(), material);
	mesh.frustumCulled = false;
	scene.add(mesh);
	let drawnFrame = -1;

	const orbit = new OrbitControls(camera, renderer.domElement);
	orbit.addEventListener('change', render);

	// ---- paste gizmo: a proxy at the paste's anchor, with the clip's box around it
	const proxy = new THREE.Object3D();
	const box = new THREE.Box3Helper(new THREE.Box3(), 0x7fff7f);
	proxy.add(box);
	scene.add(proxy);
	proxy.visible = false;
	const gizmo = new TransformControls(camera, renderer.domElement);
	gizmo.setSpace('world');
	const gizmoHelper = gizmo.getHelper();
	scene.add(gizmoHelper);
	gizmo.addEventListener('change', render); // drags, and the hovered axis lighting up
	gizmo.addEventListener('dragging-changed', (e) => {
		orbit.enabled = !e.value;
		if (!e.value) commitGizmo(); // one PATCH (one undo step) per drag, when it ends
	});

	// ---- trajectory: the path of the selected paste over its clip frames
	const pathLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x7fff7f }));
	const pathPoints = new THREE.Points(new THREE.BufferGeometry(), new THREE.PointsMaterial({ color: 0xffffff, size: 6, sizeAttenuation: false }));
	pathLine.frustumCulled = pathPoints.frustumCulled = false;
	scene.add(pathLine, pathPoints);

	function selectedPaste() {
		return editor.pastes.find((p) => p.id === editor.selectedPaste) ?? null;
	}

	/** The gizmo follows the paste (or, editing the trajectory, the path point at the playhead). */
	function placeGizmo() {
		placeGizmoAtFrame();
		render(); // the paste, the tool or the gizmo mode changed
	}

	/** placeGizmo for a new playhead (without drawing): what it shows is a function of the frame. */
	function placeGizmoAtFrame() {
		if (gizmo.dragging) return; // a refresh that lands mid-drag must not move the handle away
		const paste = selectedPaste();
		const clip = paste ? editor.clips.get(paste.clip) : null;
		if (!paste) {
			gizmo.detach();
			proxy.visible = false;
			pathLine.visible = pathPoints.visible = false;
			return;
		}
		proxy.visible = true;
		const k = Math.round(clipTimeAt(paste, editor.frame));
		const onPath = tools.trajectory && clip && k >= 0 && k < clip.frames;
		const offset = shownOffset(paste, clip);
		// Keyed channels show their value at the playhead, as the server renders the paste there.
		const time = onPath ? k : playheadClipTime(paste, clip);
		const position = keyedValue(paste, 'position', time);
		proxy.position.set(position[0] + offset[0], position[1] + offset[1], position[2] + offset[2]);
		const [w, x, y, z] = keyedValue(paste, 'rotation', time);
		proxy.quaternion.set(x, y, z, w);
		proxy.scale.fromArray(keyedValue(paste, 'scale', time));
		if (clip && clip.bbox && clip.bbox.min) {
			box.box.min.fromArray(clip.bbox.min).sub(new THREE.Vector3().fromArray(clip.anchor));
			box.box.max.fromArray(clip.bbox.max).sub(new THREE.Vector3().fromArray(clip.anchor));
		}
		// Editing the trajectory, the gizmo holds the path point at the playhead, and none when
		// the playhead is outside the clip: every path point is then free to grab.
		gizmo.setMode(onPath ? 'translate' : tools.gizmoMode);
		if (tools.trajectory && !onPath) gizmo.detach();
		else gizmo.attach(proxy);
		if (clip) drawPath(paste, clip, paste.trajectory);
	}

	/**
	 * The trajectory offset at the playhead's clip frame: the server draws the paste at its
	 * position plus this offset, so the gizmo stands there too (and a drag's position is taken
	 * back without it).
	 */
	function shownOffset(paste, clip) {
		const k = Math.round(clipTimeAt(paste, editor.frame));
		return clip && k >= 0 && k < clip.frames ? trajectoryOffset(paste.trajectory, k) : [0, 0, 0];
	}

	/** The path over the clip's frames with this trajectory (the paste's own, or a drag's preview). */
	function drawPath(paste, clip, trajectory) {
		const path = trajectoryPath({ ...paste, trajectory }, clip.frames).map((p) => new THREE.Vector3().fromArray(p.point));
		pathLine.geometry.setFromPoints(path);
		pathPoints.geometry.setFromPoints(path);
		pathLine.visible = pathPoints.visible = path.length > 1;
	}

	function commitGizmo() {
		const paste = selectedPaste();
		if (!paste) return;
		const clip = editor.clips.get(paste.clip);
		const k = Math.round(clipTimeAt(paste, editor.frame));
		const p = proxy.position.toArray();
		let fields;
		if (tools.trajectory && clip && k >= 0 && k < clip.frames) {
			fields = { trajectory: movePathPoint(paste, clip.frames, k, p) };
		} else {
			const q = proxy.quaternion;
			const offset = shownOffset(paste, clip);
			const position = [p[0] - offset[0], p[1] - offset[1], p[2] - offset[2]];
			const dragged = { position, rotation: [q.w, q.x, q.y, q.z], scale: proxy.scale.toArray() };
			const channel = GIZMO_CHANNEL[gizmo.mode];
			if (isKeyed(paste, channel)) return commitKey(paste, channel, playheadClipTime(paste, clip), dragged[channel]);
			// Keyed channels keep their constants: the gizmo showed their keyed values.
			fields = {};
			for (const c of Object.values(GIZMO_CHANNEL)) if (!isKeyed(paste, c)) fields[c] = dragged[c];
		}
		editor.attempt(() => editor.setPaste(paste.id, fields));
	}

	/** Clip time at the playhead, whose keyed values the gizmo shows and a drag keys. */
	function playheadClipTime(paste, clip) {
		return shownClipTime(paste, editor.frame, clip?.frames);
	}

	/**
	 * A drag of a keyed channel sets (or replaces) its key at the playhead, as a keyed channel
	 * behaves in Blender or Houdini: one PATCH of the paste's keys, one undo step. A press that
	 * did not move the handle adds no key.
	 */
	function commitKey(paste, channel, time, value) {
		const shown = keyedValue(paste, channel, time);
		if (value.every((v, i) => Math.abs(v - shown[i]) < 1e-9)) return;
		editor.attempt(() => editor.setKey(paste.id, channel, time, value));
	}

	// ---- picking and painting: a click that did not drag
	let down = null;
	renderer.domElement.addEventListener('pointerdown', (e) => {
		down = { x: e.clientX, y: e.clientY };
	});
	renderer.domElement.addEventListener('pointerup', async (e) => {
		if (!down || gizmo.dragging || Math.hypot(e.clientX - down.x, e.clientY - down.y) > 4) return;
		down = null;
		if (gizmo.axis !== null) return; // a click on the gizmo itself
		const raycaster = rayAt(e); // the camera as it was at the click
		if (cache.isProxy(editor.frame)) {
			// A click resolves on the whole frame: playback stops, and the whole frame replaces the proxy.
			editor.setPlaying(false);
			await cache.whole(editor.frame);
			mesh.geometry = cache.geometry(editor.frame);
		}
		if (editor.placing) {
			const hit = raycaster.intersectObject(mesh, false)[0];
			if (hit) editor.attempt(() => editor.placeAt(hit.point.toArray()));
			return;
		}
		if (tools.paint) {
			const hit = raycaster.intersectObject(mesh, false)[0];
			if (hit) editor.attempt(() => editor.paint({ frame: editor.frame, center: hit.point.toArray(), radius: tools.paintRadius * diagonal(), mode: tools.paintMode }));
			return;
		}
		const ray = { origin: raycaster.ray.origin.toArray(), direction: raycaster.ray.direction.toArray() };
		editor.attempt(() => editor.pick(ray, e.shiftKey));
	});

	function rayAt(e) {
		const rect = renderer.domElement.getBoundingClientRect();
		const ndc = new THREE.Vector2(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
		const raycaster = new THREE.Raycaster();
		raycaster.setFromCamera(ndc, camera);
		return raycaster;
	}

	const trajectoryDrag = TrajectoryDrag({ editor, tools, dom, camera, scene, gizmo, orbit, rayAt, screenOf, drawPath, render });

	function screenOf(point) {
		const v = new THREE.Vector3().fromArray(point).project(camera);
		const rect = renderer.domElement.getBoundingClientRect();
		return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
	}

	function diagonal() {
		const b = editor.animation?.bbox;
		if (!b || !b.min) return 1;
		return Math.hypot(b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]);
	}

	/** Frames the whole animation: its bounding box fills the view from a three-quarter angle. */
	function frameAll() {
		const b = editor.animation?.bbox;
		if (!b || !b.min) return;
		const min = new THREE.Vector3().fromArray(b.min);
		const max = new THREE.Vector3().fromArray(b.max);
		const center = min.clone().add(max).multiplyScalar(0.5);
		const radius = Math.max(1e-6, max.distanceTo(min) / 2);
		const distance = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
		camera.position.copy(center).add(new THREE.Vector3(0.55, -1, 0.6).normalize().multiplyScalar(distance));
		camera.near = distance / 1000;
		camera.far = distance * 20;
		camera.updateProjectionMatrix();
		orbit.target.copy(center);
		orbit.update();
		key.position.copy(center).add(new THREE.Vector3(1, -1.5, 2).multiplyScalar(radius * 4));
		key.target.position.copy(center);
		rim.position.copy(center).add(new THREE.Vector3(-1.5, 2, 0.8).multiplyScalar(radius * 4));
		rim.target.position.copy(center);
		gizmo.size = 1;
		render();
	}

	function resize() {
		const w = Math.max(1, dom.clientWidth);
		const h = Math.max(1, dom.clientHeight);
		renderer.setSize(w, h, false);
		renderer.domElement.style.width = '100%';
		renderer.domElement.style.height = '100%';
		camera.aspect = w / h;
		camera.updateProjectionMatrix();
		render();
	}

	/** Draws after a change of the scene (camera, colours, overlays, size): the images no longer show it. */
	function render() {
		if (images) images.clear();
		drawSoon();
	}

	/** Draws what only the playhead or an arrived frame changed: the flipbook's images still hold. */
	let renderQueued = false;
	function drawSoon() {
		if (renderQueued) return;
		renderQueued = true;
		requestAnimationFrame(draw);
	}

	const drawListeners = [];
	function draw() {
		renderQueued = false;
		const g = cache.geometry(editor.frame);
		if (g && mesh.geometry !== g) mesh.geometry = g; // also under a flipbook image: picking and painting ray-cast it
		mesh.visible = !!g;
		const stamp = g && images ? currentStamp(g) : null;
		if (!stamp || !images.show(editor.frame, stamp)) {
			renderer.render(scene, camera);
			if (stamp && editor.playing) images.capture(editor.frame, stamp);
		}
		if (g) {
			drawnFrame = editor.frame;
			editor.signals.frameDrawn.dispatch(editor.frame);
			for (const f of drawListeners) f(editor.frame);
		}
	}

	function currentStamp(geometry) {
		camera.updateMatrixWorld(); // orbiting moves the camera; its matrix follows at the next render
		return viewStamp(geometry.id, camera.matrixWorld.elements, camera.projectionMatrix.elements, gl.drawingBufferWidth, gl.drawingBufferHeight);
	}

	const s = editor.signals;
	s.renderRequested.add(render);
	// A frame that arrives (or is refetched) is drawn when it is the current one; the images of
	// the others are told apart by their geometry.
	s.cacheChanged.add(() => {
		if (cache.geometry(editor.frame) !== mesh.geometry) drawSoon();
	});
	s.frameChanged.add(() => {
		placeGizmoAtFrame();
		drawSoon();
	});
	s.animationLoaded.add(() => {
		mesh.geometry = new THREE.BufferGeometry();
		frameAll();
	});
	s.pastesChanged.add(placeGizmo);
	s.pasteSelected.add(placeGizmo);
	new ResizeObserver(resize).observe(dom);

	return {
		dom,
		frameAll,
		placeGizmo,
		render,
		gizmo,
		get drawnFrame() {
			return drawnFrame;
		},
		/** Window pixel of a world point (for the test hook). */
		screenOf,
		pathScreenPoints: trajectoryDrag.pathScreenPoints,
		proxyPosition: () => proxy.position.toArray(),
		/**
		 * Milliseconds to upload a geometry never drawn before and draw it once, waited for with a
		 * one-pixel read-back (for tests/bench/web_client_bench.mjs).
		 */
		timeUpload(geometry) {
			const gl = renderer.getContext();
			const pixel = new Uint8Array(4);
			gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
			const previous = mesh.geometry;
			const start = performance.now();
			mesh.geometry = geometry;
			mesh.visible = true;
			renderer.render(scene, camera);
			gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
			const ms = performance.now() - start;
			mesh.geometry = previous;
			return ms;
		},
		canvas: renderer.domElement,
		renderer,
		rendererName,
		scene,
		camera,
		mesh,
		/** The flipbook, or null (a GPU renderer, or turned off). */
		get images() {
			return images;
		},
		/** Turns the flipbook off or back on (for tests/bench, which measures both). */
		useFlipbook(on) {
			if (!on && images) images.clear();
			images = on ? flipbook : null;
		},
	};
}

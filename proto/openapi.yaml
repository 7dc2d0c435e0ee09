openapi: 3.0.3
info:
  title: stsculpt REST API
  version: "1.0.0"
  description: |
    The REST contract of `stsculpt-server`: loading liquid animations (sequences of triangle
    meshes), detecting space-time features (Manteaux et al. 2016, section 4), copying or cutting
    them into clips, pasting clips into animations (section 6), exporting edited frames and sharing
    clips in a feature library.

    This file is the authoritative contract of the REST API: every route the server answers is
    here. `tests/contract` checks that it is
    a valid OpenAPI 3 document and that its (method, path) pairs equal what
    `stsculpt-server --print-routes` prints. The batch CLI `stsculpt ... --json` prints the same
    JSON as the corresponding route (the encoders in `server/api/*.cpp` serve both).

    ## Conventions
    - Base path `/api/v1`; the paths below are written in full.
    - Bodies are JSON (`application/json`) unless a route says otherwise. Unknown fields in a
      request body are refused with a 400, so that a typo does not pass silently.
    - Errors are `application/problem+json` (RFC 9457) with the `Problem` schema: a 4xx for
      anything the client got wrong (malformed JSON, wrong types, unknown ids, a frame out of range,
      a file that does not parse), a 5xx only for real server faults. A refused request never
      changes state.
    - Authentication: `Authorization: Bearer <token>` on every route but `/api/v1/health` (the
      scheme's name in any case, RFC 7235). Only where headers cannot be set (the browser's
      `EventSource`, an `<img>`, a download link: the two event streams, the images, the clip
      file and a job's result) the same token may be passed as the query parameter `?token=`
      (security scheme `tokenQuery`); elsewhere it is ignored, since tokens in URLs reach
      histories and proxy logs. 401 without a valid token,
      403 for a resource of another user that is not shared, 404 for an id that does not exist.
    - Failed authentication is rate-limited per client address: after `--auth-fail-limit` wrong
      tokens (default 20) within `--auth-fail-window` seconds (default 60) of the first, every
      authenticated request from that address answers `429` (`TooManyRequests`, with
      `Retry-After`) until the window ends, a correct token included; other addresses are not
      affected, and a request without a token is not counted. `--auth-fail-limit 0` turns it off.
    - Limits: a body over the server's limit (256 MiB by default), announced or chunked, answers
      `413`; a request with more than 100 header fields answers `431`; a header line over 8 KiB
      or a request target over 8 KiB answers `400`/`414`. Each worker thread (`--threads`) serves
      one open connection at a time, so give more threads than concurrent clients.
    - Long work (loading, detection over all frames, export) answers `202` with a `JobAccepted`
      body; `GET /api/v1/jobs/{job}` and its Server-Sent Events follow it. A route may answer
      directly (`200`/`201`) when the work is already done.
    - Every animation has a `revision` that increases with each change (detection, paint, cut,
      paste, undo, redo); frame responses carry it in their `ETag`.
    - Durable editing: every change answered `2xx` (a load's source and name, detection
      parameters, paint strokes, feature names, clips, pastes with their fields, keys and
      trajectory, cuts, undo and redo) is written to the state's database (SQLite in `--state-dir`, or the PostgreSQL
      `--library`) before the answer, and survives a restart, a crash or `kill -9`. After a start
      the animations, their edit stacks and clips are listed at once under the same ids,
      revisions and ETags; frames and detection results come back when first asked for (a
      detection made again reports its progress as a `restore` job and `restore` events on the
      animation's stream). A procedural target (plane, ocean) is listed as `loading` until first
      asked for; that request starts its generation as a `load` job (`409` until it is done).
      A frame served after a restart is byte-identical to the one served
      before. An animation whose source vanished from the data root (or changed) stays listed with
      `state: failed` and an `error` naming the source; its routes answer `409` saying so, and it
      comes back with its edits once the source is back as it was.
    - Replicas sharing one PostgreSQL `--library` share the edits: a replica picks up another
      one's changes of an animation when that animation is opened (`GET /api/v1/animations/{id}`)
      or listed; a change made on a copy another replica changed first answers `409` (the copy is
      reloaded: repeat the change).
    - Quotas: the bytes a user's saved sessions hold (edit history, strokes, clips, export
      results) are bounded by `--user-quota` (default 10 GiB); a request that would pass it
      answers `403` (`Forbidden`, the detail naming `--user-quota`), and changes nothing. Deleting clips,
      pastes' history (by deleting the animation) or waiting for export results to expire frees
      room.
    - Ids (`{id}`, `{job}`, `{pid}`) are opaque URL-safe strings. Frame numbers `{t}` and clip
      frame numbers `{k}` are 0-based integers.
servers:
  - url: http://127.0.0.1:8080
    description: "`stsculpt-server --host 127.0.0.1 --port 8080 --data-root DIR --state-dir DIR`"
security:
  - bearerAuth: []
tags:
  - name: service
    description: Health, the caller and users.
  - name: animations
    description: Sequences loaded from the data root, and procedural targets.
  - name: frames
    description: One frame as a mesh, input or edited, with per-vertex attributes.
  - name: detection
    description: "Curvature, regions and space-time features (paper sections 3 and 4): parameters, paint, pick, the feature list."
  - name: clips
    description: Copied or cut features (the feature file, stamps, thumbnails).
  - name: pastes
    description: Pastes of clips into an animation, their fields, keys, undo and redo, events.
  - name: export
    description: Frames with every edit applied, as a zip made by a job.
  - name: jobs
    description: Long work (load, detect, export, restore) and its progress.
  - name: library
    description: The shared feature library.

paths:
  # ------------------------------------------------------------------ service
  /api/v1/health:
    get:
      tags: [service]
      operationId: getHealth
      summary: Liveness and version (no authentication)
      security: []
      responses:
        "200":
          description: The server is up.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Health" }
              example: { status: ok, version: "0.1.0" }

  /api/v1/me:
    get:
      tags: [service]
      operationId: getMe
      summary: The user the token belongs to
      responses:
        "200":
          description: The authenticated user.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Me" }
              example: { user: admin }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }

  /api/v1/memory:
    get:
      tags: [service]
      operationId: getMemory
      summary: What each part of the server's memory holds against its budget (admin only)
      description: |
        Resident bytes and budget of each structure that holds frame-sized data: decoded input
        frames, evaluated edited frames, prepared paste targets and the detection cache (what
        detection results are computed from: adjacency, curvature; per animation, summed under
        `parts`), and the encoded frame cache (server-wide). With `--memory-budget` the budgets are
        its shares: input frames 40%, detection cache 10%, edited frames 15% and prepared targets
        15% divided among the loaded animations by what each demands (deploy/configuration.md,
        Memory), encoded frames 10%; without it, each part's own
        default or flag, and no limit on the detection cache (budget null); decoded clips 5%
        (server-wide). The detection results (the component labels, which hold the region: a bit
        per vertex and 2 bytes per member) and event logs are counted, not budgeted yet. `process_resident_bytes` is the server's
        resident set (VmRSS), null where the system does not tell.
      responses:
        "200":
          description: The report.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/MemoryReport" }
              example:
                budget: 4294967296
                process_resident_bytes: 612368384
                parts:
                  input_frames: { bytes: 20987904, budget: 1717986918 }
                  edited_frames: { bytes: 3145728, budget: 644245094 }
                  prepared_targets: { bytes: 0, budget: 644245094 }
                  detection_cache: { bytes: 19922944, budget: 429496729 }
                  detection_results: { bytes: 2490368 }
                  encoded_frames: { bytes: 1048576, budget: 429496729 }
                  clips: { bytes: 412880, budget: 214748364, count: 1, decoded: 1 }
                  events: { count: 3, limit_per_animation: 256 }
                animations:
                  - id: a1b2c3
                    input_frames: { bytes: 20987904, budget: 1717986918 }
                    edited_frames: { bytes: 3145728, budget: 644245094 }
                    prepared_targets: { bytes: 0, budget: 644245094 }
                    detection_cache: { bytes: 19922944, budget: 429496729 }
                    detection_results: { bytes: 2490368 }
                    events: 3
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "429": { $ref: "#/components/responses/TooManyRequests" }

  /api/v1/users:
    post:
      tags: [service]
      operationId: createUser
      summary: Create a user (admin only) and return its token
      description: The token is shown once; the server stores only its SHA-256 hash.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/UserCreate" }
            example: { name: bob }
      responses:
        "201":
          description: The user was created.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/User" }
              example: { name: bob, token: "9f2c1e5b7a3d4c6e8f0a1b2c3d4e5f60718293a4b5c6d7e8f9a0b1c2d3e4f506" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ animations
  /api/v1/animations:
    post:
      tags: [animations]
      operationId: createAnimation
      summary: Load a sequence from the data root, or generate a procedural target
      description: |
        `source` is a folder of numbered frames (OBJ, PLY, OFF, STL, `.bobj.gz`) or a printf
        pattern such as `run/frame_%04d.obj`, relative to the server's `--data-root`; a path
        resolving outside it is refused (400 or 403). `procedural` generates a plane or a
        Tessendorf ocean to paste onto. Loading runs as a job (`kind` "load"); until it is done the
        animation's other routes answer 409.

        A source with more frame files than the server's `--max-frames` (default 10000) or whose
        frame files hold more bytes on disk in all than `--max-source-bytes` (default 16 GiB) is
        refused with 400 before any frame is read; the detail names the limit and its value, e.g.
        "source 'big-run' has more than 10000 frame files, over the server's limit (--max-frames 10000)".
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/AnimationCreate" }
            examples:
              sequence:
                value: { name: splash, source: splash-flip-64 }
              plane:
                value: { name: plane, procedural: { kind: plane, size: 2, resolution: 129, frames: 48 } }
      responses:
        "202":
          description: Loading started.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/AnimationAccepted" }
              example: { id: a1, job: j1 }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    get:
      tags: [animations]
      operationId: listAnimations
      summary: The animations the user may see
      responses:
        "200":
          description: A list, possibly empty.
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/AnimationSummary" }
              example:
                - { id: a1, name: splash, source: splash-flip-64, frames: 64, owner: admin, revision: 3, state: ready }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }

  /api/v1/animations/{id}:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    get:
      tags: [animations]
      operationId: getAnimation
      summary: One animation
      responses:
        "200":
          description: The animation; while its loading job runs (or after it failed) only the `AnimationLoading` fields.
          content:
            application/json:
              schema:
                oneOf:
                  - $ref: "#/components/schemas/Animation"
                  - $ref: "#/components/schemas/AnimationLoading"
              example:
                id: a1
                name: splash
                source: splash-flip-64
                format: obj
                frames: 2
                revision: 0
                bbox: { min: [0, 0, 0], max: [1, 1, 0.5] }
                frame_info: [{ vertices: 8120, faces: 16236 }, { vertices: 8204, faces: 16404 }]
                frame_numbers: [1, 2]
                gaps: []
                owner: admin
                state: ready
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }
    delete:
      tags: [animations]
      operationId: deleteAnimation
      summary: Unload an animation (its files in the data root stay)
      responses:
        "204": { description: Deleted. }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ frames
  /api/v1/animations/{id}/frames/{t}:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
      - $ref: "#/components/parameters/FrameIndex"
    get:
      tags: [frames]
      operationId: getFrame
      summary: One frame as a mesh (Draco by default, PLY or OBJ on request)
      description: |
        The media type follows the `format` query parameter when given, else `Accept`:
        `application/vnd.google.draco` (the default, also for `*/*`, no `Accept` or any other
        type), `application/ply` (binary; the requested attributes as vertex properties) or
        `model/obj` (positions and faces only: asking for attributes in OBJ is a 400). Draco carries the
        requested per-vertex attributes as generic attributes of the same mesh, in the order the
        `X-Attributes` header names them (after the position), so they stay aligned through
        Draco's vertex reordering.

        The `ETag` names the animation's revision (and the query), so a client that sends it back
        in `If-None-Match` gets `304` until the frame changes. While a detection with a playhead
        runs (putDetection), its window's frames asked for `region` or `curvature` without
        `feature` come from that detection, and their ETag ends in `-preview-<job>`.
      parameters:
        - name: edited
          in: query
          description: "`1` (default): the frame with every paste and cut applied; `0`: the original input frame."
          schema: { type: integer, enum: [0, 1], default: 1 }
        - name: attributes
          in: query
          description: |
            Comma-separated per-vertex attributes to include: `curvature` (diffused curvature, in
            units of 1/L(M)), `region` (1 inside the detected region R^t, else 0), `feature` (index
            in `GET .../features` of the space-time feature the vertex belongs to, -1 for none).
            Empty or absent: none. They always describe the vertices of the frame sent. An edited
            frame whose geometry differs from its input frame's (a paste or a cut changed it, with
            or without changing the vertex count) gets attributes of its own: `curvature` and
            `region` computed on the edited mesh with the detection's parameters (beta, lambda,
            gamma, threshold mode, morphology; the frame's paint strokes applied, vertex strokes
            through the vertices that did not move), `feature` the input frame's label where an
            edited vertex coincides with an input vertex (within 1e-5 L(M)) and -1 elsewhere (the
            feature list itself is the input's: edited frames are not segmented again). A frame no
            edit changed gets the detection's own arrays, byte for byte what `edited=0` gives.
            An unknown name is a 400; attributes before any detection are a 409 (no other attribute request is).
          style: form
          explode: false
          schema:
            type: array
            items: { type: string, enum: [curvature, region, feature] }
          example: [curvature, region, feature]
        - name: format
          in: query
          description: "Overrides `Accept` (handy in a browser address bar): `draco`, `ply` or `obj`."
          schema: { type: string, enum: [draco, ply, obj] }
        - name: lod
          in: query
          description: |
            A level-of-detail proxy of at most this many triangles, for playback and scrubbing: a
            frame with more is simplified with meshoptimizer, by quadric edge collapse up to 200k
            triangles and by vertex clustering on a grid past that (an order of magnitude faster),
            so the proxy's vertices are a subset of the frame's and carry their attributes as they are;
            a frame with no more is sent whole. The response's `X-Lod` header says what was sent.
            Proxies are cached per frame, revision and budget like any frame. Picks, paint
            strokes and pastes always resolve on the full-resolution frame.
          schema: { type: integer, minimum: 1, maximum: 999999999 }
        - name: If-None-Match
          in: header
          description: "An `ETag` from an earlier response for this frame (or `*`)."
          schema: { type: string }
        - name: Accept
          in: header
          schema:
            type: string
            default: application/vnd.google.draco
            enum: [application/vnd.google.draco, application/ply, model/obj, "*/*"]
      responses:
        "200":
          description: The frame.
          headers:
            ETag:
              description: Strong validator that changes with the animation's revision (quoted string).
              schema: { type: string }
              example: '"a1-r3-t12-e1-curvature,region"'
            X-Attributes:
              description: |
                Draco and PLY responses: the attributes in attribute order after the position,
                comma-separated, each `name:components:encoding`, e.g.
                `curvature:1:levels7/0=-71.1/36.3=-14.3/81.4=0/126.6=69.8/127=71.1,region:1:uint8,feature:1:int16`.
                Empty when no attribute was requested. In Draco, an attribute whose values in
                this frame are all integers (`region`, `feature`) travels exactly as the
                narrowest of `uint8`, `int16` and `int32` that holds them. `curvature` travels
                as levels: `levelsB/L0=V0/L1=V1/...` says each vertex holds an integer level
                0..2^B-1 (`uint8` when B <= 8, else `int16`; B is `--draco-attribute-bits`), and
                its curvature is the piecewise-linear interpolation of the knots Lk=Vk (levels
                from 0 to 2^B-1, levels and values strictly increasing, 2 to 64 knots; the
                decimals are float32's shortest round trip). The knots come from the detection's
                `color_range`: they span [min(signed low, -magnitude high), max(signed high,
                magnitude high)], the interval the colour maps tell apart (values outside are
                clamped to it), and give each stretch levels in proportion to the faster of the
                two maps' units there (the signed map sends [signed low, 0] and [0, signed high]
                each to half of [-1, 1], the magnitude map |v| in [0, magnitude high] to [0, 1]),
                so that a level step is the same step of the map's unit everywhere. The client's
                palette is evenly spaced in CIELAB along that unit. Without a detection range the
                curvature is `float32qB` (quantised by Draco to B bits over the frame's range),
                and with `--draco-attribute-bits 0` exact `float32`. PLY carries every attribute
                as exact `float32`. `feature` is the index of the vertex's feature in
                `GET /api/v1/animations/{id}/features` (-1 outside every feature).
              schema: { type: string }
            X-Revision:
              description: The animation's revision the frame was evaluated at.
              schema: { type: integer, minimum: 0 }
            X-Lod:
              description: |
                With `lod`, when the frame had more triangles than asked for: `triangles=N;
                source-triangles=M; distance=D`, D the largest distance from up to 4096 evenly
                spaced frame vertices to the proxy's surface, in the frame's units (the proxy's own
                vertices lie on the frame). Absent when the frame was sent whole.
              schema: { type: string }
              example: "triangles=20000; source-triangles=1532416; distance=0.0041"
            Cache-Control:
              description: "`private, no-cache` (revalidate with `If-None-Match`)."
              schema: { type: string }
          content:
            application/vnd.google.draco:
              schema: { type: string, format: binary }
            application/ply:
              schema: { type: string, format: binary }
            model/obj:
              schema: { type: string }
        "304":
          description: Not modified (the `If-None-Match` ETag is current).
          headers:
            ETag:
              schema: { type: string }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ detection
  /api/v1/animations/{id}/detection:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    put:
      tags: [detection]
      operationId: putDetection
      summary: Set the detection parameters and (re)detect features over all frames
      description: |
        Every field is optional; a missing one keeps its default (not its previous value). Only
        the stages a change affects are recomputed (beta/lambda: diffusion onwards; gamma,
        threshold, morphology: regions onwards; aggregation: linking only). Answers 200 when done
        quickly, else 202 with a job (`kind` "detect") whose result is a `DetectionResult`.

        With `playhead`, the `window` frames nearest to it are computed first. The answer then
        comes as soon as they are (202 with `ready_frames`, unless the rest is expected within
        50 ms, at the window's time per frame, and is done by then: a small animation answers
        200 as without a playhead), and the job's
        events carry `ready_frames` too. Until the job ends, those frames are
        served with the new parameters' `region` and `curvature` (`getFrame`: the ETag carries
        `-preview-<job>`; curvature is clamped to the colour range in force before the change).
        A request for `feature`, or for another frame's attributes, waits for the whole detection.
      parameters:
        - name: playhead
          in: query
          required: false
          description: The frame the user looks at (0-based); its window is computed first.
          schema: { type: integer, minimum: 0 }
        - name: window
          in: query
          required: false
          description: "How many frames nearest to the playhead (the earlier of two as near) come first; needs `playhead`."
          schema: { type: integer, minimum: 1, default: 25 }
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/DetectionParameters" }
            example: { beta: 10, gamma: 25, morphology: [{ op: close, order: 4 }] }
      responses:
        "200":
          description: Detection done.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/DetectionResult" }
              example: { features: 17, aggregation: connected, revision: 4, color_range: { signed: [-14.29, 69.82], magnitude: [0.0, 71.14], samples: 1048576 } }
        "202":
          description: Detection runs as a job; with a playhead, its window's frames are ready.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/DetectionAccepted" }
              example: { job: "j-4f1c2a", ready_frames: [0, 1, 2, 3, 4, 5] }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }
    get:
      tags: [detection]
      operationId: getDetection
      summary: The detection parameters in force (every field, defaults included)
      responses:
        "200":
          description: The parameters, and whether a detection has run.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/DetectionInForce" }
              example:
                detected: true
                beta: 10
                gamma: 25
                lambda: 1
                threshold: signed
                morphology: [{ op: close, order: 4 }]
                aggregation: { weights: [0.6, 0.2, 0.2], epsilon: 0.003, method: connected, predict_position: false, split_epsilon: 0.001 }
                color_range: { signed: [-14.29, 69.82], magnitude: [0.0, 71.14], samples: 1048576 }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/paint:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [detection]
      operationId: paint
      summary: Paint vertices into or out of one frame's region (the paper's painting tool)
      description: |
        Either a list of vertices or every vertex within a sphere. Strokes are per-frame overrides
        applied after threshold and morphology, in order; the features are re-aggregated.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/PaintRequest" }
            example: { frame: 12, center: [0.4, 0.5, 0.2], radius: 0.05, mode: add }
      responses:
        "200":
          description: Painted; the feature count and revision after the stroke.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/DetectionResult" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/features:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    get:
      tags: [detection]
      operationId: listFeatures
      summary: The space-time features detected with the parameters in force, most salient first
      description: |
        The features offered, ordered by `rank` (salience). The domain's boundary (`boundary`) and
        noise (`noise`) are left out unless asked for; they stay pickable (noise) and coloured by
        the curvature map. `index` ties each entry to the frames' `feature` attribute.
        Before any detection the list is empty (`GET .../detection` says `detected: false`); 409
        is an animation still loading or whose source vanished.
      parameters:
        - name: include_boundary
          in: query
          description: "`1`: list the domain's boundary features too."
          schema: { type: integer, enum: [0, 1], default: 0 }
        - name: include_noise
          in: query
          description: "`1`: list noise features too (fewer than 3 frames or never 20 vertices)."
          schema: { type: integer, enum: [0, 1], default: 0 }
      responses:
        "200":
          description: The features (as `stsculpt detect --json`).
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/Feature" }
              example:
                - id: 0
                  index: 2
                  start: 3
                  end: 5
                  kind: drop
                  label: closed drop
                  name: ""
                  boundary: false
                  noise: false
                  salience: 0.42
                  rank: 1
                  max_parts: 2
                  frames:
                    - { t: 3, component: 1, parts: [1], vertices: 210, closed: true, center: [0.5, 0.5, 0.8], area: 0.012, volume: 0.0004 }
                    - { t: 4, component: 0, parts: [0, 3], vertices: 206, closed: true, center: [0.5, 0.5, 0.76], area: 0.011, volume: 0.0004 }
                    - { t: 5, component: 2, parts: [2], vertices: 198, closed: true, center: [0.5, 0.5, 0.72], area: 0.011, volume: 0.0004 }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/features/{fid}:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
      - name: fid
        in: path
        required: true
        description: A feature id of the detection in force.
        schema: { type: integer, minimum: 0 }
    patch:
      tags: [detection]
      operationId: nameFeature
      summary: Name a feature
      description: |
        The name stays with the feature through later detections, paint and clear while a new
        feature still matches it (most of its vertices in most of the old one's, and the other
        way round); an empty name removes it. Bumps the animation's revision; saved before the
        answer, like every change, so it is there after a restart.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [name]
              additionalProperties: false
              properties:
                name: { type: string, maxLength: 200 }
            example: { name: bow wave }
      responses:
        "200":
          description: The feature as listed.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Feature" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/pick:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [detection]
      operationId: pick
      summary: The feature at a vertex, or under a ray (a click)
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/PickRequest" }
            example: { frame: 12, ray: { origin: [0.5, -2, 0.5], direction: [0, 1, 0] } }
      responses:
        "200":
          description: |
            The picked vertex and feature; `feature` (with `start`, `end`) is null when the vertex
            is in no feature, or only in the domain's boundary without `include_boundary` (then
            `hidden` names it); `vertex` is null when the ray hits nothing.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Pick" }
              example: { feature: 4, vertex: 8000, start: 9, end: 21, hidden: null }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ clips
  /api/v1/clips:
    post:
      tags: [clips]
      operationId: createClip
      summary: Copy or cut features of an animation into a clip ("the current feature")
      description: |
        `copy` leaves the animation as it is; `cut` also adds a cut edit to it (undoable), so the
        animation's revision increases and the response carries it.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/ClipCreate" }
            example: { animation: a1, features: [4], mode: copy }
      responses:
        "201":
          description: The clip.
          headers:
            Location:
              required: true
              description: "`/api/v1/clips/{id}` of the new clip."
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/ClipCreated" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/clips/import:
    post:
      tags: [clips]
      operationId: importClip
      summary: Import a feature file (as written by `GET /clips/{id}/file` or `stsculpt copy`)
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: { type: string, format: binary }
      responses:
        "201":
          description: The imported clip.
          headers:
            Location:
              required: true
              description: "`/api/v1/clips/{id}` of the new clip."
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Clip" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "413": { $ref: "#/components/responses/PayloadTooLarge" }

  /api/v1/clips/{id}:
    parameters:
      - $ref: "#/components/parameters/ClipId"
    get:
      tags: [clips]
      operationId: getClip
      summary: One clip (as `stsculpt clip info --json`)
      responses:
        "200":
          description: The clip.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Clip" }
              example:
                id: c1
                name: crown
                source: splash
                frames: 12
                start: 9
                end: 20
                anchor: [0.5, 0.5, 0.25]
                up: [0, 0, 1]
                representation: auto
                bbox: { min: [0.3, 0.3, 0.2], max: [0.7, 0.7, 0.6] }
                representations: { mesh: 5, differential: 6, stitched_mesh: 0, relative_mesh: 1 }
                folded_frames: 0
                features: [{ id: 4, start: 9, end: 20, frames: [{ frame: 9, kind: mesh, reason: "closed part", stamp_error: null, stamp_transfer_error: null, round_trip_error: null }, { frame: 10, kind: relative_mesh, reason: "the stamp misses 2.1% of L(F) in place", stamp_error: 0.021, stamp_transfer_error: null, round_trip_error: 0 }] }]
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    delete:
      tags: [clips]
      operationId: deleteClip
      summary: Delete a clip that no paste of any animation's stack uses
      description: |
        The clip answers 404 from then on and its bytes stop counting toward the owner's
        `--user-quota`. An undo step that brings back a paste of it still works (its file is kept
        while an undo or redo step names it, and removed once none does). 409 while a paste in an
        animation's current stack uses it (the detail names the animation and the paste).
      responses:
        "204": { description: Deleted. }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/clips/{id}/file:
    parameters:
      - $ref: "#/components/parameters/ClipId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [clips]
      operationId: getClipFile
      summary: The clip as a binary feature file (`proto/feature-file.md`)
      responses:
        "200":
          description: The feature file.
          headers:
            Content-Disposition:
              schema: { type: string }
          content:
            application/octet-stream:
              schema: { type: string, format: binary }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/clips/{id}/stamps/{k}/displacement.exr:
    parameters:
      - $ref: "#/components/parameters/ClipId"
      - $ref: "#/components/parameters/StampIndex"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [clips]
      operationId: getStampDisplacement
      summary: The displacement stamp of clip frame k (OpenEXR, float RGB = xyz displacement)
      responses:
        "200":
          description: The stamp.
          content:
            image/x-exr:
              schema: { type: string, format: binary }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/clips/{id}/stamps/{k}/normal.exr:
    parameters:
      - $ref: "#/components/parameters/ClipId"
      - $ref: "#/components/parameters/StampIndex"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [clips]
      operationId: getStampNormal
      summary: The normal stamp of clip frame k (OpenEXR, float RGB = normal)
      responses:
        "200":
          description: The stamp.
          content:
            image/x-exr:
              schema: { type: string, format: binary }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/clips/{id}/thumbnail.png:
    parameters:
      - $ref: "#/components/parameters/ClipId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [clips]
      operationId: getClipThumbnail
      summary: A PNG thumbnail of the clip
      responses:
        "200":
          description: The thumbnail.
          content:
            image/png:
              schema: { type: string, format: binary }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  # ------------------------------------------------------------------ pastes and history
  /api/v1/animations/{id}/pastes:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [pastes]
      operationId: createPaste
      summary: Paste a clip into the animation
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/PasteCreate" }
            example:
              clip: c1
              position: [0.2, 0.5, 0.1]
              rotation: [1, 0, 0, 0]
              scale: [1, 1, 1]
              start_frame: 3
              time_scale: 1
              fade_in: 0
              fade_out: 2
              trajectory: { "0": [0, 0, 0], "11": [0.1, 0, 0] }
      responses:
        "201":
          description: The paste was added.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/EditResult" }
              example: { id: p1, revision: 5 }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }
    get:
      tags: [pastes]
      operationId: listPastes
      summary: The animation's pastes in stack order
      responses:
        "200":
          description: The pastes.
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/Paste" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/pastes/{pid}:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
      - $ref: "#/components/parameters/PasteId"
    patch:
      tags: [pastes]
      operationId: updatePaste
      summary: Change any subset of a paste's fields (a gizmo drag, a retime)
      description: Fields not given keep their values; `clip` may name another clip (the same placement applies to it).
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/PasteUpdate" }
            example: { position: [0.3, 0.5, 0.1], time_scale: 0.5 }
      responses:
        "200":
          description: Changed.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/EditResult" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }
    delete:
      tags: [pastes]
      operationId: deletePaste
      summary: Remove a paste (undoable)
      responses:
        "200":
          description: Removed; the new revision.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/EditResult" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/undo:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [pastes]
      operationId: undo
      summary: Revert the last change (paste, paste change, paste removal, cut)
      description: Undo is itself a change and bumps the revision; 409 when there is nothing to undo.
      responses:
        "200":
          description: Undone.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/RevisionChange" }
              example: { revision: 6, frames: [3, 4, 5] }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/redo:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [pastes]
      operationId: redo
      summary: Redo the last undone change
      description: 409 when there is nothing to redo.
      responses:
        "200":
          description: Redone.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/RevisionChange" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/history:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    get:
      tags: [pastes]
      operationId: getHistory
      summary: The changes in order, with the current position (redoable ones after it)
      responses:
        "200":
          description: The history.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/History" }
              example:
                revision: 7
                position: 1
                can_undo: true
                can_redo: true
                entries:
                  - { description: "paste crown (c1) at frame 3", revision: 5 }
                  - { description: "edit paste p1", revision: 6 }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  /api/v1/animations/{id}/project:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    get:
      tags: [pastes]
      operationId: getProject
      summary: The animation's edit stack as a project file for `stsculpt render`
      description: >-
        The project JSON of server/api/project_json.h (`stsculpt paste` writes the same format):
        target.sequence is the animation's source, detection the current parameters, each clip
        named "<clip id>.stsclip" with the CRC-32 of its bytes. Save it beside the clip files
        (GET /api/v1/clips/{id}/file) and render it, on the source or, with `render --target SEQ`,
        on a full-resolution sequence of as many frames (pastes transfer, cuts do not).
      responses:
        "200":
          description: The project file.
          content:
            application/json:
              schema:
                type: object
                required: [format, version, target, clips, edits]
                properties:
                  format: { type: string, enum: [stsculpt-project] }
                  version: { type: integer }
                  target:
                    type: object
                    required: [sequence, frames]
                    properties:
                      sequence: { type: string }
                      frames: { type: integer }
                      checksum: { type: string }
                  detection: { type: object }
                  clips:
                    type: array
                    items:
                      type: object
                      required: [file, checksum]
                      properties:
                        file: { type: string }
                        checksum: { type: string }
                  edits: { type: array, items: { type: object } }
              example:
                format: stsculpt-project
                version: 1
                target: { sequence: splash-flip-32, frames: 32 }
                clips: [{ file: c1.stsclip, checksum: 1a2b3c4d }]
                edits: [{ type: paste, clip: 0, position: [0.1, 0, 0.2], time_scale: 0.5 }]
        "401": { $ref: "#/components/responses/Unauthorized" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }
        "429": { $ref: "#/components/responses/TooManyRequests" }

  /api/v1/animations/{id}/events:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [pastes]
      operationId: animationEvents
      summary: Server-Sent Events, one per revision with the frames it changed
      description: |
        `text/event-stream`. The stream opens at once with
        `event: hello` / `data: {"revision": r, "next_event": n}`: the revision now and the `id`
        the next event will have. Each change then sends
        `event: revision` / `data: {"revision": r, "frames": [t, ...], "description": "..."}` (a
        `RevisionChange`, with the history entry's description). While an animation is restored
        after a restart, `event: restore` / `data: {"job": id, "state": s, "progress": p}` follows
        its restore job (state as in `Job`, progress in [0, 1]);
        each event has an `id:` (its index), and a reconnecting client's `Last-Event-ID` resumes
        after it (without it, only events from now on). Comments (`: keep-alive`) keep the
        connection open. Pass the token as `?token=` from a browser's `EventSource`.
      parameters:
        - name: Last-Event-ID
          in: header
          description: The `id` of the last event received (sent by `EventSource` when it reconnects).
          schema: { type: string }
      responses:
        "200":
          description: The event stream (stays open).
          content:
            text/event-stream:
              schema:
                type: string
                description: "Events `hello`, `revision` (a RevisionChange as JSON) and `restore`."
              example: "event: hello\ndata: {\"revision\":5,\"next_event\":0}\n\nid: 0\nevent: revision\ndata: {\"revision\":6,\"frames\":[3,4,5],\"description\":\"undo\"}\n\n"
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  # ------------------------------------------------------------------ export
  /api/v1/animations/{id}/export:
    parameters:
      - $ref: "#/components/parameters/AnimationId"
    post:
      tags: [export]
      operationId: exportAnimation
      summary: Export frames as mesh files; the job's result is a zip
      description: |
        Runs as a job (`kind` "export") whose result, once done, is a zip of files
        `frame_%04d.obj|.ply|.bobj.gz` (t = target frame) at `GET /api/v1/jobs/{job}/result`.
        The zip is written into the state dir frame by frame, so the server's memory holds one
        frame whatever the range; entries are stored (not compressed), with zip64 records past
        4 GiB or 65535 entries. The owner's quota (`--user-quota`) is checked after every frame:
        an export that would pass it fails with the quota named and leaves no file.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/ExportRequest" }
            example: { format: ply, frames: [0, 63], edited: true }
      responses:
        "202":
          description: Export started.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/JobAccepted" }
              example: { job: j7 }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ jobs
  /api/v1/jobs/{job}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job's state and progress
      responses:
        "200":
          description: The job.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Job" }
              example: { id: j7, kind: export, state: running, progress: 0.4, error: null, result: null }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    delete:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a job (beyond the outline; the server's route table adds it)
      description: |
        Asks the job to stop: a queued job never starts, a running one stops at its next check
        and ends in state `cancelled` (an export keeps no result). A job already finished is
        left as it is. Follow `GET /api/v1/jobs/{job}` or its events for the final state.
      responses:
        "202":
          description: Cancellation requested; the job as it is now.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Job" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/jobs/{job}/events:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [jobs]
      operationId: jobEvents
      summary: Server-Sent Events of a job's progress and state
      description: |
        `text/event-stream`. The current state at once, then each progress or state change:
        `event: progress` while the job is queued or running, `event: end` for its final state
        (done, failed, cancelled), with `data:` the `Job` as JSON; the stream closes after `end`.
        Comments (`: keep-alive`) every few seconds. Pass the token as `?token=` from `EventSource`.
      responses:
        "200":
          description: The event stream.
          content:
            text/event-stream:
              schema:
                type: string
                description: "Events whose `data` is a Job as JSON."
              example: "event: progress\ndata: {\"id\":\"j7\",\"kind\":\"export\",\"state\":\"running\",\"progress\":0.5,\"error\":null,\"result\":null}\n\n"
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/jobs/{job}/result:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [jobs]
      operationId: getJobResult
      summary: The result of a finished job (an export's zip)
      description: |
        409 while the job is queued or running, or when it failed or was cancelled; 404 for a job
        whose result is JSON only (see `result` in `GET /api/v1/jobs/{job}`). An export's file is
        kept on disk (`--state-dir/results/<job>`) for `--export-ttl` seconds after the job ends
        (default 86400), restarts included; after that this answers 404 saying it expired, while
        `GET /api/v1/jobs/{job}` still reports the job done. A job cut off by a restart is
        reported `failed` with an `error` saying so. The file is sent from disk in pieces.
      responses:
        "200":
          description: "The file result: for export jobs a zip (`Content-Disposition: attachment; filename=\"<name>-export.zip\"`)."
          headers:
            Content-Disposition:
              schema: { type: string }
          content:
            application/zip:
              schema: { type: string, format: binary }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/Conflict" }

  # ------------------------------------------------------------------ library
  /api/v1/library:
    post:
      tags: [library]
      operationId: addLibraryItem
      summary: Save a clip in the feature library
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/LibraryItemCreate" }
            example: { clip: c1, name: crown splash, tags: [splash], visibility: shared }
      responses:
        "201":
          description: The library item.
          headers:
            Location:
              required: true
              description: "`/api/v1/library/{id}` of the new item."
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/LibraryItem" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    get:
      tags: [library]
      operationId: listLibrary
      summary: The user's own items and every shared item, newest first
      parameters:
        - name: q
          in: query
          description: >-
            Case-insensitive substring of the name or a tag; empty matches all. At most 200 bytes
            of UTF-8 without control characters, else 400.
          schema: { type: string, maxLength: 200 }
        - name: tag
          in: query
          description: An exact tag; empty matches all. At most 64 bytes of UTF-8 without control characters, else 400.
          schema: { type: string, maxLength: 64 }
      responses:
        "200":
          description: The items.
          content:
            application/json:
              schema:
                type: array
                items: { $ref: "#/components/schemas/LibraryItem" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }

  /api/v1/library/{id}:
    parameters:
      - $ref: "#/components/parameters/LibraryItemId"
    get:
      tags: [library]
      operationId: getLibraryItem
      summary: One library item
      responses:
        "200":
          description: The item.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/LibraryItem" }
              example:
                id: l1
                owner: admin
                name: crown splash
                tags: [splash]
                visibility: shared
                clip_sha256: "3a7bd3e2360a3d29eea436fcfb7e44c735d117c42d1c1835420b6b9942dd4f1b"
                clip_bytes: 482113
                created: 1767225600
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    patch:
      tags: [library]
      operationId: updateLibraryItem
      summary: Change an item's name, tags or visibility (owner only)
      description: >-
        Any subset of name, tags (replacing every tag) and visibility, at least one. The rules of
        `POST /library` apply; a refused request changes nothing.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/LibraryItemUpdate" }
            example: { tags: [splash, crown], visibility: shared }
      responses:
        "200":
          description: The item as it is now.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/LibraryItem" }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }
    delete:
      tags: [library]
      operationId: deleteLibraryItem
      summary: Delete a library item (owner only)
      responses:
        "204": { description: Deleted. }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/library/{id}/thumbnail.png:
    parameters:
      - $ref: "#/components/parameters/LibraryItemId"
    get:
      security:
        - bearerAuth: []
        - tokenQuery: []
      tags: [library]
      operationId: getLibraryThumbnail
      summary: The item's PNG thumbnail
      responses:
        "200":
          description: The thumbnail.
          content:
            image/png:
              schema: { type: string, format: binary }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

  /api/v1/library/{id}/clip:
    parameters:
      - $ref: "#/components/parameters/LibraryItemId"
    post:
      tags: [library]
      operationId: clipFromLibrary
      summary: A clip made from the item, ready to paste
      responses:
        "201":
          description: The new clip (owned by the caller).
          headers:
            Location:
              required: true
              description: "`/api/v1/clips/{id}` of the new clip."
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Clip" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "429": { $ref: "#/components/responses/TooManyRequests" }
        "403": { $ref: "#/components/responses/Forbidden" }
        "404": { $ref: "#/components/responses/NotFound" }

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: "`Authorization: Bearer <token>`: the admin token (`--admin-token`, `STSCULPT_ADMIN_TOKEN`, or printed at first start) or one from `POST /api/v1/users`."
    tokenQuery:
      type: apiKey
      in: query
      name: token
      description: The same token as the query parameter `?token=`, for the browser's `EventSource` and image URLs, which cannot set headers.

  parameters:
    AnimationId:
      name: id
      in: path
      required: true
      description: Animation id.
      schema: { type: string, pattern: "^[A-Za-z0-9_-]+$" }
    ClipId:
      name: id
      in: path
      required: true
      description: Clip id.
      schema: { type: string, pattern: "^[A-Za-z0-9_-]+$" }
    LibraryItemId:
      name: id
      in: path
      required: true
      description: Library item id.
      schema: { type: string, pattern: "^[A-Za-z0-9_-]+$" }
    JobId:
      name: job
      in: path
      required: true
      description: Job id.
      schema: { type: string, pattern: "^[A-Za-z0-9_-]+$" }
    PasteId:
      name: pid
      in: path
      required: true
      description: Paste id (as returned by `POST .../pastes`).
      schema: { type: string, pattern: "^[A-Za-z0-9_-]+$" }
    FrameIndex:
      name: t
      in: path
      required: true
      description: Frame number, 0-based, below the animation's `frames` (404 otherwise).
      schema: { type: integer, minimum: 0 }
    StampIndex:
      name: k
      in: path
      required: true
      description: >-
        Stamp number: the k-th differential (stamped) frame of the clip in clip order, 0-based,
        below the clip's `representations.differential` (404 otherwise; 400 when not a
        non-negative integer).
      schema: { type: integer, minimum: 0 }

  responses:
    BadRequest:
      description: Malformed JSON, a wrong type, a value out of range, an unknown field, or a file that does not parse.
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: about:blank
            title: Bad Request
            status: 400
            detail: "request body: field 'lambda' must be in (0, 1]"
    Unauthorized:
      description: No token, or one that is not valid.
      headers:
        WWW-Authenticate:
          schema: { type: string }
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    Forbidden:
      description: A resource of another user that is not shared, an admin-only route, a path outside the data root, or a change that would take the user's stored bytes over `--user-quota` (loading, paint, clips, pastes, exports; nothing is stored).
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: about:blank
            title: Forbidden
            status: 403
            detail: "user 'alice' stores 10737000000 bytes; 524288 more would pass its quota of 10737418240 bytes (--user-quota): delete clips, animations or wait for export results to expire"
    NotFound:
      description: An id that does not exist, or a frame number out of range.
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    Conflict:
      description: The resource is not in a state for this (still loading, nothing to undo or redo, a job not done, a name taken, a clip still pasted, an animation whose source vanished from the data root or changed, a copy another replica changed first).
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: about:blank
            title: Conflict
            status: 409
            detail: "animation 'a1' failed to load: its source 'splash-flip-32' cannot be opened any more (...); its saved edits are kept and come back once the source is there again"
    PayloadTooLarge:
      description: The body is larger than the server's limit (256 MiB by default).
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    TooManyRequests:
      description: Too many failed authentications from this client address; retry after the given seconds.
      headers:
        Retry-After:
          description: Whole seconds until the address is served again.
          schema: { type: integer, minimum: 1 }
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: about:blank
            title: Too Many Requests
            status: 429
            detail: "too many failed authentications from this address; retry in 42 s"

  schemas:
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail]
      properties:
        type: { type: string, description: "A URI reference naming the problem type; `about:blank` when it is just the status." }
        title: { type: string, description: The status's short text. }
        status: { type: integer, minimum: 400, maximum: 599 }
        detail: { type: string, description: "What was wrong, naming the field or file." }
        instance: { type: string }
      additionalProperties: true
      example: { type: about:blank, title: Not Found, status: 404, detail: "animation 'zz' does not exist" }

    Health:
      type: object
      required: [status, version]
      properties:
        status: { type: string, enum: [ok] }
        version: { type: string }

    Me:
      type: object
      required: [user]
      properties:
        user: { type: string, description: The user name. }
        admin: { type: boolean }

    MemoryPart:
      type: object
      required: [bytes, budget]
      properties:
        bytes: { type: integer, minimum: 0, description: Resident now. }
        budget: { type: integer, minimum: 1, description: "What it is kept under (least recently used go first)." }

    CountedBytes:
      type: object
      required: [bytes]
      properties:
        bytes: { type: integer, minimum: 0, description: Resident now; no budget. }

    DetectionCachePart:
      type: object
      required: [bytes, budget]
      properties:
        bytes: { type: integer, minimum: 0, description: Resident now (as of the detector's last call). }
        budget: { type: integer, minimum: 1, nullable: true, description: "What it is kept under (least recently read frames go first); null: no limit." }

    MemoryReport:
      type: object
      required: [budget, process_resident_bytes, parts, animations]
      properties:
        budget: { type: integer, nullable: true, description: "--memory-budget, or null when the parts are set one by one." }
        process_resident_bytes: { type: integer, nullable: true }
        parts:
          type: object
          required: [input_frames, edited_frames, prepared_targets, detection_cache, detection_results, encoded_frames, clips, events]
          properties:
            input_frames: { $ref: "#/components/schemas/MemoryPart" }
            edited_frames: { $ref: "#/components/schemas/MemoryPart" }
            prepared_targets: { $ref: "#/components/schemas/MemoryPart" }
            detection_cache: { $ref: "#/components/schemas/DetectionCachePart" }
            detection_results: { $ref: "#/components/schemas/CountedBytes" }
            encoded_frames: { $ref: "#/components/schemas/MemoryPart" }
            clips:
              type: object
              description: >-
                Clips in memory, decoded. Past the budget the least recently used one that no
                paste or undo step holds is released (its feature file stays in the session store
                and is decoded again when next used); the clip used last always stays.
              required: [bytes, budget, count, decoded]
              properties:
                bytes: { type: integer, minimum: 0, description: "Heap bytes of the decoded clips (meshes, stamps)." }
                budget: { type: integer, minimum: 1 }
                count: { type: integer, minimum: 0, description: "Clips the server holds (not deleted)." }
                decoded: { type: integer, minimum: 0, description: "Of those, and of deleted ones that undo steps hold, the ones in memory." }
            events:
              type: object
              required: [count, limit_per_animation]
              properties:
                count: { type: integer, minimum: 0 }
                limit_per_animation: { type: integer, minimum: 1, description: "Older events are dropped from an animation's log (its event stream)." }
        animations:
          type: array
          description: The loaded animations (ones still loading are left out).
          items:
            type: object
            required: [id, input_frames, edited_frames, prepared_targets, detection_cache, detection_results, events]
            properties:
              id: { type: string }
              input_frames: { $ref: "#/components/schemas/MemoryPart" }
              edited_frames: { $ref: "#/components/schemas/MemoryPart" }
              prepared_targets: { $ref: "#/components/schemas/MemoryPart" }
              detection_cache: { $ref: "#/components/schemas/DetectionCachePart" }
              detection_results: { $ref: "#/components/schemas/CountedBytes" }
              events: { type: integer, minimum: 0 }

    UserCreate:
      type: object
      required: [name]
      additionalProperties: false
      properties:
        name: { type: string, minLength: 1, maxLength: 64, pattern: "^[A-Za-z0-9_.-]+$" }

    User:
      type: object
      required: [name, token]
      properties:
        name: { type: string }
        token: { type: string, description: "32 random bytes as hex; shown only in this response." }

    Vec3:
      type: array
      description: "[x, y, z]"
      items: { type: number }
      minItems: 3
      maxItems: 3
      example: [0.5, 0.5, 0.3]

    NullableVec3:
      type: array
      nullable: true
      description: "[x, y, z], or null for the bounds of an empty box."
      items: { type: number }
      minItems: 3
      maxItems: 3

    Quat:
      type: array
      description: "A rotation quaternion [w, x, y, z] (normalised by the server; not all zero)."
      items: { type: number }
      minItems: 4
      maxItems: 4
      example: [1, 0, 0, 0]

    BBox:
      type: object
      description: Axis-aligned bounding box; `min` and `max` are null for an empty box.
      required: [min, max]
      properties:
        min: { $ref: "#/components/schemas/NullableVec3" }
        max: { $ref: "#/components/schemas/NullableVec3" }
      example: { min: [0, 0, 0], max: [1, 1, 0.5] }

    FrameInfo:
      type: object
      required: [vertices, faces]
      properties:
        vertices: { type: integer, minimum: 0 }
        faces: { type: integer, minimum: 0 }

    AnimationState:
      type: string
      enum: [loading, ready, failed]
      description: "`loading` while its loading job runs; `failed` when it failed (see `error`)."

    AnimationSummary:
      type: object
      required: [id, name, frames, owner, revision]
      properties:
        id: { type: string }
        name: { type: string }
        source: { type: string }
        frames: { type: integer, nullable: true, minimum: 0, description: null until loaded. }
        owner: { type: string }
        revision: { type: integer, minimum: 0 }
        state: { $ref: "#/components/schemas/AnimationState" }

    AnimationLoading:
      type: object
      description: An animation whose loading job has not finished, or failed.
      required: [id, name, owner, source, state]
      properties:
        id: { type: string }
        name: { type: string }
        owner: { type: string }
        source: { type: string }
        state: { type: string, enum: [loading, failed] }
        error: { type: string, nullable: true }

    Animation:
      type: object
      description: "As `stsculpt info --json` (encoder `server/api/animation_json.cpp`)."
      required: [id, name, frames, revision, bbox, frame_info]
      properties:
        id: { type: string }
        name: { type: string }
        source: { type: string, description: "Relative to the data root, or `procedural:<kind>`." }
        format: { type: string, description: "The input frames' format: obj, ply, off, stl, bobj." }
        frames: { type: integer, minimum: 0 }
        revision: { type: integer, minimum: 0 }
        bbox: { $ref: "#/components/schemas/BBox" }
        frame_info:
          type: array
          description: Per frame, its vertex and face counts.
          items: { $ref: "#/components/schemas/FrameInfo" }
        frame_numbers:
          type: array
          description: Per frame, the number in its file name.
          items: { type: integer, minimum: 0 }
        gaps:
          type: array
          description: "[first, last] of each run of missing file numbers (reported, never renumbered)."
          items:
            type: array
            items: { type: integer, minimum: 0 }
            minItems: 2
            maxItems: 2
        owner: { type: string }
        state: { type: string, enum: [ready] }

    AnimationCreate:
      description: A sequence from the data root, or a procedural target.
      oneOf:
        - $ref: "#/components/schemas/AnimationFromSource"
        - $ref: "#/components/schemas/AnimationProcedural"

    AnimationFromSource:
      type: object
      required: [source]
      additionalProperties: false
      properties:
        name: { type: string, description: "Display name; default: the source's folder name." }
        source:
          type: string
          minLength: 1
          description: A folder of numbered frames or a printf pattern (`run/frame_%04d.obj`), relative to the data root.

    AnimationProcedural:
      type: object
      required: [procedural]
      additionalProperties: false
      properties:
        name: { type: string, description: "Display name; default: the kind (plane, ocean)." }
        procedural:
          oneOf:
            - $ref: "#/components/schemas/ProceduralPlane"
            - $ref: "#/components/schemas/ProceduralOcean"
          discriminator:
            propertyName: kind
            mapping:
              plane: "#/components/schemas/ProceduralPlane"
              ocean: "#/components/schemas/ProceduralOcean"

    ProceduralPlane:
      type: object
      description: "A still flat square: resolution x resolution vertices over [-size/2, size/2]^2 at z = 0, the same in every frame."
      required: [kind]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [plane] }
        size: { type: number, exclusiveMinimum: true, minimum: 0, default: 2 }
        resolution: { type: integer, minimum: 2, maximum: 4097, default: 129 }
        frames: { type: integer, minimum: 1, maximum: 100000, default: 48 }

    ProceduralOcean:
      type: object
      description: A Tessendorf FFT ocean ((resolution + 1)^2 vertices per frame over [-size/2, size/2]^2).
      required: [kind]
      additionalProperties: false
      properties:
        kind: { type: string, enum: [ocean] }
        size: { type: number, exclusiveMinimum: true, minimum: 0, default: 20, description: "Side of the periodic patch, metres." }
        resolution: { type: integer, minimum: 4, maximum: 2048, default: 128, description: "FFT grid per side, a power of two." }
        frames: { type: integer, minimum: 1, maximum: 100000, default: 48 }
        fps: { type: number, exclusiveMinimum: true, minimum: 0, default: 24 }
        wind_speed: { type: number, default: 12, description: "m/s; the largest wave is V^2 / g." }
        wind_direction_degrees: { type: number, default: 0 }
        choppiness: { type: number, minimum: 0, default: 1.2 }
        amplitude: { type: number, minimum: 0, default: 1 }
        small_wave_cutoff: { type: number, minimum: 0, default: 0.001, description: Metres. }
        depth: { type: number, exclusiveMinimum: true, minimum: 0, default: 200, description: "Water depth, metres." }
        seed: { type: integer, minimum: 0, maximum: 4294967295, default: 0 }

    AnimationAccepted:
      type: object
      required: [id, job]
      properties:
        id: { type: string, description: The new animation's id. }
        job: { type: string, description: The loading job. }

    JobAccepted:
      type: object
      required: [job]
      additionalProperties: true
      properties:
        job: { type: string }

    DetectionAccepted:
      type: object
      required: [job]
      additionalProperties: false
      properties:
        job: { type: string }
        ready_frames:
          type: array
          items: { type: integer, minimum: 0 }
          description: "With a playhead: the frames served with the new parameters already, ascending."

    MorphologyStep:
      type: object
      required: [op]
      additionalProperties: false
      properties:
        op: { type: string, enum: [erode, dilate, open, close] }
        order: { type: integer, minimum: 0, maximum: 1000, default: 1, description: Ring count of the topological filter. }

    AggregationParameters:
      type: object
      additionalProperties: false
      properties:
        weights:
          type: array
          description: "(w_d, w_s, w_v) of equation 5: distance, size and volume terms; each finite and >= 0."
          items: { type: number, minimum: 0 }
          minItems: 3
          maxItems: 3
          default: [0.6, 0.2, 0.2]
        epsilon:
          type: number
          exclusiveMinimum: true
          minimum: 0
          default: 0.003
          description: "Path links whose (dimensionless) cost is above epsilon are dropped; equal is kept. The paper's 0.3 admits any pair within 0.7 L(M) (core/README.md, \"Detection defaults\")."
        method:
          type: string
          enum: [connected, greedy, optimal]
          default: connected
          description: |
            `greedy`: Algorithm 1, cheapest links first, each feature a path; `optimal`: a
            minimum-cost path cover per frame pair; `connected`: greedy's paths plus split and merge
            links (a frame feature no path reaches, or leaves, joined to its cheapest neighbour
            frame feature within `split_epsilon`): a feature is a connected set of frame features
            and may have several parts on a frame (a bow wave, a crown breaking up).
        predict_position:
          type: boolean
          default: false
          description: Measure the distance term of path links from a constant-velocity extrapolation of the incoming link.
        split_epsilon:
          type: number
          exclusiveMinimum: true
          minimum: 0
          default: 0.001
          description: "`connected` only: split and merge links whose cost is above this are dropped."

    DetectionParameters:
      type: object
      additionalProperties: false
      description: |
        The body of `PUT /animations/{id}/detection` and of `stsculpt --params FILE`; every field
        optional (defaults below); unknown fields, here and in `aggregation` and `morphology`
        steps, are refused (400). `GET` returns every field (`DetectionInForce`).

        **gamma is in units of 1/L(M)**, L(M) being the diagonal of the bounding box of the whole
        input sequence: curvature is scale-free, so one gamma serves sequences in metres and in
        normalised units. Its default 25 (the curvature 2/r of a sphere of radius L/12.5) therefore
        differs in value from the outline's example `"gamma": 0.5`, which would select nearly
        everything; likewise the default morphology is a closing of order 4, not 2.
      properties:
        beta: { type: integer, minimum: 0, maximum: 10000, default: 10, description: "Diffusion iterations (equation 2)." }
        gamma: { type: number, default: 25, description: "Curvature threshold (equation 3), in units of 1/L(M); finite." }
        lambda:
          type: number
          exclusiveMinimum: true
          minimum: 0
          maximum: 1
          default: 1
          description: "Diffusion factor, in (0, 1]."
        threshold:
          type: string
          enum: [signed, magnitude]
          default: signed
          description: "`signed`: curvature > gamma (convex features: crests, jets, droplets), as the paper; `magnitude`: |curvature| > gamma."
        morphology:
          type: array
          description: Topological filters applied in order after the threshold.
          items: { $ref: "#/components/schemas/MorphologyStep" }
          default: [{ op: close, order: 4 }]
        aggregation: { $ref: "#/components/schemas/AggregationParameters" }
      example:
        beta: 10
        gamma: 25
        lambda: 1
        threshold: signed
        morphology: [{ op: close, order: 4 }]
        aggregation: { weights: [0.6, 0.2, 0.2], epsilon: 0.003, method: connected, predict_position: false, split_epsilon: 0.001 }

    DetectionInForce:
      type: object
      description: "`GET .../detection`: every parameter, plus `detected`."
      required: [beta, gamma, lambda, threshold, morphology, aggregation, detected, color_range]
      properties:
        beta: { $ref: "#/components/schemas/DetectionParameters/properties/beta" }
        gamma: { $ref: "#/components/schemas/DetectionParameters/properties/gamma" }
        lambda: { $ref: "#/components/schemas/DetectionParameters/properties/lambda" }
        threshold: { $ref: "#/components/schemas/DetectionParameters/properties/threshold" }
        morphology: { $ref: "#/components/schemas/DetectionParameters/properties/morphology" }
        aggregation: { $ref: "#/components/schemas/DetectionParameters/properties/aggregation" }
        detected: { type: boolean, description: "Whether a detection has run (paint, pick and naming a feature need one: 409 before; the feature list is empty before)." }
        color_range:
          description: The colour-map range of the detection in force; null before any detection.
          anyOf:
            - $ref: "#/components/schemas/CurvatureColorRange"
            - { type: object, nullable: true, enum: [null] }

    CurvatureColorRange:
      type: object
      description: |
        Robust colour-map range of the diffused curvature over every frame of the sequence, in
        units of 1/L(M): the 2nd and 98th percentiles (sliver triangles make min/max useless), of
        the signed values and of their magnitude |curvature| (splash-flip-64 with the defaults:
        [-14.29, 69.82] and [0, 71.14]). The same for every frame, so a colour means the same
        curvature throughout; it changes with beta, lambda and new frame geometry, not with gamma,
        morphology or paint.
      required: [signed, magnitude, samples]
      properties:
        signed: { type: array, items: { type: number }, minItems: 2, maxItems: 2, description: "[low, high] of the curvature." }
        magnitude: { type: array, items: { type: number }, minItems: 2, maxItems: 2, description: "[low, high] of |curvature|." }
        samples: { type: integer, minimum: 0, description: Finite values the percentiles were taken from. }
      example: { signed: [-14.29, 69.82], magnitude: [0.0, 71.14], samples: 1048576 }

    DetectionResult:
      type: object
      required: [features, aggregation, revision, color_range]
      properties:
        features: { type: integer, minimum: 0, description: "Number of space-time features (every one, boundary and noise included)." }
        aggregation: { type: string, enum: [connected, greedy, optimal], description: The aggregation method that made the features. }
        revision: { type: integer, minimum: 0 }
        color_range: { $ref: "#/components/schemas/CurvatureColorRange" }

    PaintRequest:
      description: A list of vertices, or every vertex within a sphere, painted into (add) or out of (remove) frame `frame`'s region.
      oneOf:
        - $ref: "#/components/schemas/PaintVertices"
        - $ref: "#/components/schemas/PaintSphere"

    PaintVertices:
      type: object
      required: [frame, vertices]
      additionalProperties: false
      properties:
        frame: { type: integer, minimum: 0 }
        vertices:
          type: array
          items: { type: integer, minimum: 0 }
        mode: { type: string, enum: [add, remove], default: add }

    PaintSphere:
      type: object
      required: [frame, center, radius]
      additionalProperties: false
      properties:
        frame: { type: integer, minimum: 0 }
        center: { $ref: "#/components/schemas/Vec3" }
        radius: { type: number, minimum: 0 }
        mode: { type: string, enum: [add, remove], default: add }

    FeatureFrame:
      type: object
      required: [t, component, parts, vertices, closed, center, area, volume]
      description: "One frame of a space-time feature: the statistics of the union of its parts there (area-weighted centre, summed area, vertices and volume)."
      properties:
        t: { type: integer, minimum: 0, description: The frame. }
        component: { type: integer, minimum: 0, description: "The lowest of `parts`." }
        parts:
          type: array
          minItems: 1
          items: { type: integer, minimum: 0 }
          description: "The frame features (connected components of R^t, ascending) the feature has in frame t: one for `greedy` and `optimal`, one or more for `connected`."
        vertices: { type: integer, minimum: 0, description: The parts' vertex count. }
        closed: { type: boolean, description: "True when every part is a closed surface (a droplet), deleted rather than replaced when cut." }
        center: { $ref: "#/components/schemas/Vec3" }
        area: { type: number, minimum: 0 }
        volume: { type: number, description: "Enclosed volume (closed) or that of the surface closed by its boundary's fan." }

    Feature:
      type: object
      description: "A space-time feature (encoder `features_json` in `server/api/detection_json.cpp`)."
      required: [id, index, start, end, kind, label, name, boundary, noise, salience, rank, max_parts, frames]
      properties:
        id: { type: integer, minimum: 0 }
        index: { type: integer, minimum: 0, description: "The value of the per-vertex `feature` attribute of the frame routes for this feature." }
        start: { type: integer, minimum: 0, description: First frame. }
        end: { type: integer, minimum: 0, description: Last frame (inclusive). }
        kind:
          type: string
          enum: [drop, splash, wave, boundary]
          description: "What it is (core/include/stsculpt/features/feature_catalog.h): closed in most frames; a sheet or jet; travelling along the surface; the domain's boundary (on the walls in most frames, barely moving: the wall meniscus, the floor's corner ring, a static obstacle)."
        label: { type: string, enum: ["closed drop", "splash or crown", "wave", "boundary"], description: "`kind` as a list shows it." }
        name: { type: string, maxLength: 200, description: "The name given with PATCH .../features/{fid}, empty when none; it stays with the feature through re-detections while a new feature still matches it." }
        boundary: { type: boolean, description: "`kind` is boundary: hidden from lists and pick unless asked for." }
        noise: { type: boolean, description: "Spans fewer than 3 frames or never has 20 vertices: folded away from lists unless asked for; still pickable." }
        salience: { type: number, minimum: 0, description: "(span / frames) x sqrt(mean area) / L(M) x mean curvature (units of 1 / L(M)): the ranking key." }
        rank: { type: integer, minimum: 0, description: "0 for the most salient feature of the detection (boundary and noise included), then 1, ..." }
        max_parts: { type: integer, minimum: 1, description: The most parts it has on one frame. }
        frames:
          type: array
          description: "One entry per frame start..end, in order."
          items: { $ref: "#/components/schemas/FeatureFrame" }

    Ray:
      type: object
      required: [origin, direction]
      additionalProperties: false
      properties:
        origin: { $ref: "#/components/schemas/Vec3" }
        direction: { $ref: "#/components/schemas/Vec3" }

    PickRequest:
      oneOf:
        - type: object
          required: [frame, vertex]
          additionalProperties: false
          properties:
            frame: { type: integer, minimum: 0 }
            vertex: { type: integer, minimum: 0 }
            include_boundary: { type: boolean, default: false, description: "Offer a boundary feature (hidden by default)." }
        - type: object
          required: [frame, ray]
          additionalProperties: false
          properties:
            frame: { type: integer, minimum: 0 }
            ray: { $ref: "#/components/schemas/Ray" }
            include_boundary: { type: boolean, default: false, description: "Offer a boundary feature (hidden by default)." }

    Pick:
      type: object
      description: "Encoder `pick_json`: every field present, null when there is nothing."
      required: [feature, vertex, start, end, hidden]
      properties:
        feature: { type: integer, nullable: true, minimum: 0 }
        vertex: { type: integer, nullable: true, minimum: 0 }
        start: { type: integer, nullable: true, minimum: 0 }
        end: { type: integer, nullable: true, minimum: 0 }
        hidden:
          type: object
          nullable: true
          description: "When the vertex is only in the domain's boundary and `include_boundary` was not set: that feature (`feature` stays null)."
          required: [feature, kind]
          properties:
            feature: { type: integer, minimum: 0 }
            kind: { type: string, enum: [boundary] }

    ClipCreate:
      type: object
      required: [animation, features]
      additionalProperties: false
      properties:
        animation: { type: string, description: Animation id. }
        features:
          type: array
          minItems: 1
          items: { type: integer, minimum: 0 }
          description: Feature ids of the detection in force.
        mode: { type: string, enum: [copy, cut], default: copy }
        name: { type: string }
        representation:
          type: string
          enum: [auto, stamps, relative]
          default: auto
          description: |
            How open frames are stored. `stamps`: the paper's differential representation (a
            height field over the feature's smoothed base S'). `relative`: the part's own mesh with,
            per vertex, its point on the base; a paste re-seats it on the target's surface, so it
            follows the target's waves and keeps overhangs (a crown's walls, a jet). `auto`: a
            stamp where both its round trip and its paste on a flat target are within 1% of L(F),
            else the relative mesh (unless that does worse in place). Closed parts are meshes in
            every mode.

    ClipFeature:
      type: object
      required: [id, start, end, frames]
      properties:
        id: { type: integer, minimum: 0, description: The source feature's id. }
        start: { type: integer, minimum: 0 }
        end: { type: integer, minimum: 0 }
        frames:
          type: array
          description: One entry per frame of the feature, in order.
          items: { $ref: "#/components/schemas/ClipFrameInfo" }

    ClipFrameInfo:
      type: object
      description: |
        How one frame of a copied feature is stored, and why, with the errors measured at copy
        time relative to L(F) (null where not measured: closed parts, files before 1.1 or 1.2).
        The round trip: the frame cut from its source and inserted back in place, the largest
        distance from a source vertex to where it ended up. The stamp's transfer error: the stamp
        pasted on a flat plane at its base, against the part moved there. `stitched_mesh` frames
        come only from clips made before version 1.2.
      required: [frame, kind, reason, stamp_error, stamp_transfer_error, round_trip_error]
      properties:
        frame: { type: integer, minimum: 0, description: Source frame. }
        kind: { type: string, enum: [mesh, differential, stitched_mesh, relative_mesh] }
        reason: { type: string, description: "Why this representation, in words (as `stsculpt clip info` prints it), e.g. \"the stamp misses 4.2% of L(F) in place\"." }
        stamp_error: { type: number, nullable: true, minimum: 0, description: The differential representation's round trip error. }
        stamp_transfer_error: { type: number, nullable: true, minimum: 0, description: The differential representation's error pasted on a flat target. }
        round_trip_error: { type: number, nullable: true, minimum: 0, description: The stored representation's round trip error. }

    Clip:
      type: object
      description: |
        A copied or cut feature (encoder `server/api/clip_json.cpp`, as `stsculpt clip info --json`).
        `start`/`end` are source frames. `anchor` is the clip's base: the point of the undisturbed
        surface the feature stands on (for a crown that starts as a falling drop, where the drop
        lands), which a paste's `position` places; `up` is that surface's normal, the axis a
        paste's `height` offsets along. `bbox` is its extent over all frames in source coordinates: of each frame's feature and of what it carries (a part's grown rings, a stamp's window).
      required: [id, name, source, frames, start, end, anchor, up, representation, bbox, representations, folded_frames, features]
      properties:
        id: { type: string }
        name: { type: string }
        source: { type: string, description: Name of the animation it was taken from. }
        frames: { type: integer, minimum: 0 }
        start: { type: integer, minimum: 0 }
        end: { type: integer, minimum: 0 }
        anchor: { $ref: "#/components/schemas/Vec3" }
        up: { $ref: "#/components/schemas/Vec3" }
        representation: { type: string, enum: [auto, stamps, relative], description: The mode the clip was copied with. }
        bbox: { $ref: "#/components/schemas/BBox" }
        representations:
          type: object
          description: How many frames are stored in each kind (ClipFrameInfo.kind).
          required: [mesh, differential, stitched_mesh, relative_mesh]
          properties:
            mesh: { type: integer, minimum: 0 }
            differential: { type: integer, minimum: 0 }
            stitched_mesh: { type: integer, minimum: 0 }
            relative_mesh: { type: integer, minimum: 0 }
        folded_frames: { type: integer, minimum: 0, description: Frames whose stamps fold over. }
        features:
          type: array
          items: { $ref: "#/components/schemas/ClipFeature" }

    ClipCreated:
      description: The clip; after a cut also the animation's new revision.
      allOf:
        - $ref: "#/components/schemas/Clip"
        - type: object
          properties:
            revision: { type: integer, minimum: 0, description: "mode `cut` only: the animation's revision after the cut." }

    Curve:
      type: object
      description: |
        Keyframes over clip time: `keys` is a list of `[t, value]` with t increasing; value is
        a Vec3 for position and scale, a Quat for rotation, a number for weight.
      required: [keys]
      additionalProperties: false
      properties:
        interpolation: { type: string, enum: [linear, smooth], default: linear }
        keys:
          type: array
          items:
            type: array
            minItems: 2
            maxItems: 2
            items:
              oneOf:
                - type: number
                - type: array
                  items: { type: number }
                  minItems: 3
                  maxItems: 4
      example: { interpolation: smooth, keys: [[0, [0, 0, 0]], [11, [0.2, 0, 0]]] }

    PasteKeys:
      type: object
      description: Keyframed parameters; where a curve has keys it replaces the constant (weight multiplies the fades).
      additionalProperties: false
      properties:
        position: { $ref: "#/components/schemas/Curve" }
        rotation: { $ref: "#/components/schemas/Curve" }
        scale: { $ref: "#/components/schemas/Curve" }
        weight: { $ref: "#/components/schemas/Curve" }

    PasteFields:
      type: object
      additionalProperties: false
      description: |
        The fields of a paste a request sets (unknown fields are refused, 400): which clip, where
        and when it is pasted. Clip time runs over the clip's frames 0..frames-1;
        target frame t shows clip time (t - start_frame) * time_scale. `position` places the
        clip's base (`anchor`): a point of the target's surface seats the feature on that surface,
        its open parts re-seated on the surface around it and its drops at their height above
        the base. Rotation and scale apply about the base.
      properties:
        clip: { type: string, description: Clip id. }
        position: { $ref: "#/components/schemas/Vec3" }
        height: { type: number, default: 0, description: "Raises (> 0) or lowers the base above `position` along the clip's rotated `up`, in target units: closed parts (a falling drop) move with it; open frames stay seated on the target surface." }
        rotation: { $ref: "#/components/schemas/Quat" }
        scale:
          description: "Per-axis factors [sx, sy, sz], none 0 (default [1, 1, 1]); a single number is a uniform scale (read as [s, s, s])."
          oneOf:
            - $ref: "#/components/schemas/Vec3"
            - type: number
        start_frame: { type: number, default: 0, description: Target frame of the clip's first frame. }
        time_scale: { type: number, exclusiveMinimum: true, minimum: 0, default: 1, description: "> 0; 0.5 lasts twice as long." }
        fade_in: { type: number, minimum: 0, default: 0, description: Target frames over which the weight rises from 0 to 1. }
        fade_out: { type: number, minimum: 0, default: 0, description: Target frames over which it falls back to 0 at the end. }
        trajectory:
          type: object
          description: "Per clip frame (key: the frame number as a decimal string), an offset [dx, dy, dz] added to the position, interpolated linearly between keyed frames."
          additionalProperties: { $ref: "#/components/schemas/Vec3" }
          example: { "0": [0, 0, 0], "11": [0.1, 0, 0] }
        keys: { $ref: "#/components/schemas/PasteKeys" }

    PasteCreate:
      description: |
        `POST .../pastes`: `clip` and any of the paste fields. Defaults put the clip back where and
        when it was taken from: position = the clip's `anchor`, start_frame = the clip's `start`,
        rotation [1, 0, 0, 0], scale [1, 1, 1], time_scale 1, no fades, no trajectory.
      allOf:
        - $ref: "#/components/schemas/PasteFields"
        - type: object
          required: [clip]

    PasteUpdate:
      description: "`PATCH .../pastes/{pid}`: any subset of the paste fields, `clip` included."
      allOf:
        - $ref: "#/components/schemas/PasteFields"

    Paste:
      type: object
      description: A paste as listed by `GET .../pastes`, every field present.
      required: [id, clip, position, height, rotation, scale, start_frame, time_scale, fade_in, fade_out, trajectory]
      properties:
        id: { type: string }
        clip: { $ref: "#/components/schemas/PasteFields/properties/clip" }
        position: { $ref: "#/components/schemas/PasteFields/properties/position" }
        height: { $ref: "#/components/schemas/PasteFields/properties/height" }
        rotation: { $ref: "#/components/schemas/PasteFields/properties/rotation" }
        scale: { $ref: "#/components/schemas/PasteFields/properties/scale" }
        start_frame: { $ref: "#/components/schemas/PasteFields/properties/start_frame" }
        time_scale: { $ref: "#/components/schemas/PasteFields/properties/time_scale" }
        fade_in: { $ref: "#/components/schemas/PasteFields/properties/fade_in" }
        fade_out: { $ref: "#/components/schemas/PasteFields/properties/fade_out" }
        trajectory: { $ref: "#/components/schemas/PasteFields/properties/trajectory" }
        keys: { $ref: "#/components/schemas/PasteFields/properties/keys" }

    EditResult:
      type: object
      required: [id, revision]
      properties:
        id: { type: string, description: The paste's id. }
        revision: { type: integer, minimum: 0 }
        frames:
          type: array
          description: Target frames the change touched.
          items: { type: integer, minimum: 0 }

    RevisionChange:
      type: object
      required: [revision, frames]
      properties:
        description: { type: string, description: "SSE events only: what changed (\"detection\", \"undo\", \"paste ...\")." }
        revision: { type: integer, minimum: 0 }
        frames:
          type: array
          description: Frames whose edited content changed.
          items: { type: integer, minimum: 0 }

    HistoryEntry:
      type: object
      required: [description, revision]
      properties:
        description: { type: string, example: "paste crown at frame 3" }
        revision: { type: integer, minimum: 0, description: The revision after this change. }

    History:
      type: object
      required: [revision, position, entries]
      properties:
        revision: { type: integer, minimum: 0 }
        position: { type: integer, minimum: 0, description: "Number of changes in force; entries from this index on are redoable." }
        can_undo: { type: boolean }
        can_redo: { type: boolean }
        entries:
          type: array
          items: { $ref: "#/components/schemas/HistoryEntry" }

    ExportRequest:
      type: object
      required: [format]
      additionalProperties: false
      properties:
        format: { type: string, enum: [obj, ply, bobj] }
        frames:
          type: array
          description: "[first, last], inclusive; default every frame."
          items: { type: integer, minimum: 0 }
          minItems: 2
          maxItems: 2
        edited: { type: boolean, default: true, description: "false: the input frames." }

    Job:
      type: object
      required: [id, state, progress, error, result]
      properties:
        id: { type: string }
        kind: { type: string, description: "`load`, `detect` or `export`." }
        state: { type: string, enum: [queued, running, done, failed, cancelled] }
        progress: { type: number, minimum: 0, maximum: 1 }
        error: { type: string, nullable: true, description: When failed. }
        ready_frames:
          type: array
          items: { type: integer, minimum: 0 }
          description: "A detection run with a playhead, once its window is computed: those frames, ascending (putDetection)."
        result:
          type: object
          nullable: true
          additionalProperties: true
          description: "When done: load: {\"animation\": id, \"frames\": n}; detect: a DetectionResult; export: {\"frames\": n, \"bytes\": b, \"url\": \"/api/v1/jobs/{job}/result\"} (the zip itself at that URL)."

    LibraryItemCreate:
      type: object
      required: [clip]
      additionalProperties: false
      properties:
        clip: { type: string, description: Clip id. }
        name: { type: string, description: "Default: the clip's name." }
        tags:
          type: array
          items: { type: string, minLength: 1 }
          default: []
        visibility: { type: string, enum: [private, shared], default: private }

    LibraryItemUpdate:
      type: object
      additionalProperties: false
      minProperties: 1
      properties:
        name: { type: string, minLength: 1, maxLength: 200 }
        tags:
          type: array
          maxItems: 32
          items: { type: string, minLength: 1, maxLength: 64 }
        visibility: { type: string, enum: [private, shared] }

    LibraryItem:
      type: object
      required: [id, owner, name, tags, visibility]
      properties:
        id: { type: string }
        owner: { type: string }
        name: { type: string }
        tags:
          type: array
          items: { type: string }
        visibility: { type: string, enum: [private, shared] }
        clip_sha256: { type: string, pattern: "^[0-9a-f]{64}$", description: Content address of the clip file. }
        clip_bytes: { type: integer, minimum: 0 }
        created: { type: integer, description: "Creation time, seconds since 1970." }

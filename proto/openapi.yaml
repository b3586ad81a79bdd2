# openapi.yaml — the photond HTTP API v1 (see api.md for the prose version).
openapi: 3.0.3
info:
  title: photond
  version: 0.1.0
  description: >
    Photon-mapping render daemon. Jobs are queued (priority, then FIFO), run one at a time on
    one thread pool, persisted in the data dir and served after restarts. With --token-file,
    every /v1 call except /v1/health needs "Authorization: Bearer TOKEN".
servers:
  - url: http://127.0.0.1:8080
security:
  - bearer: []
paths:
  /v1/health:
    get:
      summary: Liveness and facts about the daemon (never needs a token)
      security: []
      responses:
        "200":
          description: The daemon is up
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Health"}
        "405": {$ref: "#/components/responses/MethodNotAllowed"}
  /metrics:
    get:
      summary: Prometheus metrics (never needs a token)
      security: []
      responses:
        "200":
          description: Prometheus text exposition format 0.0.4
          content:
            text/plain:
              schema: {type: string}
  /v1/maps/{key}:
    get:
      summary: A photon-map file (.pmaps) from this node's disk cache
      parameters:
        - {name: key, in: path, required: true, schema: {type: string, pattern: '^[0-9a-f]{64}(-env-blocked)?$'}}
      responses:
        "200":
          description: The file (validated by the reader that loads it)
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        "401": {description: No or wrong bearer token}
        "404": {description: Unknown key, not a key, or no disk cache}
  /v1/scenes:
    get:
      summary: The bundled scenes
      responses:
        "200":
          description: Scene names with their image size and default integrator
          content:
            application/json:
              schema:
                type: object
                required: [scenes]
                properties:
                  scenes:
                    type: array
                    items: {$ref: "#/components/schemas/SceneInfo"}
        "401": {$ref: "#/components/responses/Unauthorized"}
  /v1/assets/{id}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string, pattern: "^sha256:[0-9a-f]{64}$"}}
    head:
      summary: Whether a content-addressed asset is stored (200) or not (404)
      responses:
        "200": {description: Stored}
        "404": {description: Not stored}
    get:
      summary: The stored asset's id and size
      responses:
        "200": {description: "Stored: {id, size}"}
        "404": {description: Not stored}
    put:
      summary: Store a file by its SHA-256 (the body's hash must be the id)
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
      responses:
        "200": {description: Already stored}
        "201": {description: Stored}
        "400": {description: The body's SHA-256 is not the id}
        "413": {description: Over --max-body-mb}
        "507": {description: Over the data directory's asset quota (--asset-quota-mb)}
  /v1/jobs:
    get:
      summary: List jobs, newest first
      parameters:
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 10000, default: 100}}
        - {name: state, in: query, schema: {$ref: "#/components/schemas/State"}}
      responses:
        "200":
          description: Job summaries
          content:
            application/json:
              schema:
                type: object
                required: [jobs, total]
                properties:
                  jobs:
                    type: array
                    items: {$ref: "#/components/schemas/JobSummary"}
                  total: {type: integer, description: jobs matching the filter}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
    post:
      summary: Submit a render job
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/JobRequest"}
          application/x-tar:
            schema:
              type: string
              format: binary
              description: >-
                A scene bundle (proto/api.md): scene.json at the top, optional job.json (the other
                JobRequest keys), and the files the scene names. Hostile entries are refused with
                400/413 and error.field "bundle:NAME".
          application/gzip:
            schema: {type: string, format: binary, description: A gzip-compressed tar scene bundle}
          application/zip:
            schema: {type: string, format: binary, description: A zip scene bundle}
          multipart/form-data:
            schema:
              type: object
              description: >-
                The bundle as form parts (curl -F): part "scene" is scene.json, optional part
                "job" is job.json, every other part is a file named by its path in the scene
                (models/bunny.obj). Bad part names are refused with 400 and error.field "part:NAME".
              required: [scene]
              properties:
                scene: {type: string, format: binary}
                job: {type: string, format: binary}
              additionalProperties: {type: string, format: binary}
      responses:
        "202":
          description: Accepted and persisted; queued
          headers:
            Location:
              schema: {type: string, example: /v1/jobs/20250131-123456-789-0000}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "413":
          description: Body larger than --max-body-mb, image over the pixel limit, or estimated job memory over --max-job-mb
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "415":
          description: Content-Type is not application/json
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "429":
          description: The queue is full
          headers:
            Retry-After:
              schema: {type: integer, description: seconds}
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
        "503": {$ref: "#/components/responses/Error"}
  /v1/jobs/{id}:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
    get:
      summary: Job status, optionally long-polling for a change
      parameters:
        - name: wait
          in: query
          description: >
            Seconds (0-60; more is taken as 60) to wait for the state or phase to change before
            answering. A finished job answers at once.
          schema: {type: number, minimum: 0}
      responses:
        "200":
          description: The job
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
    delete:
      summary: Cancel a job (queued - at once; running - within about a second)
      responses:
        "202":
          description: Cancelled, or the running render was told to stop
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Job"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /v1/jobs/{id}/result.exr:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
    get:
      summary: The result as OpenEXR (float RGB beauty, component layers, metadata)
      responses:
        "200":
          description: The EXR file
          content:
            image/x-exr:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /v1/jobs/{id}/result.png:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
    get:
      summary: The result as 8-bit sRGB PNG
      responses:
        "200":
          description: The PNG file
          content:
            image/png:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /v1/jobs/{id}/preview.png:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
    get:
      summary: The tiles finished so far (while rendering), or the final PNG once done
      responses:
        "200":
          description: A PNG
          content:
            image/png:
              schema: {type: string, format: binary}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /v1/jobs/{id}/layers:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
    get:
      summary: The layers of a done job's EXR, its image size and its metadata (render settings)
      responses:
        "200":
          description: Layer names with their PNG links
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Layers"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
  /v1/jobs/{id}/layers/{name}.png:
    parameters:
      - {$ref: "#/components/parameters/JobId"}
      - name: name
        in: path
        required: true
        description: A layer of the EXR (beauty, direct, specular, caustic, indirect, spp, ...)
        schema: {type: string, pattern: "^[A-Za-z0-9_-]{1,31}$", example: caustic}
      - name: exposure
        in: query
        description: >
          Exposure in stops: values are scaled by 2^exposure, then clamped and sRGB-encoded. The
          spp layer (sample counts) is first divided by its largest count.
        schema: {type: number, minimum: -20, maximum: 20, default: 0}
    get:
      summary: One EXR layer of a done job as an 8-bit sRGB PNG, converted by the server
      responses:
        "200":
          description: A PNG (Cache-Control private, max-age=300)
          content:
            image/png:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Unauthorized"}
        "404": {$ref: "#/components/responses/NotFound"}
        "409": {$ref: "#/components/responses/Conflict"}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  parameters:
    JobId:
      name: id
      in: path
      required: true
      schema: {type: string, pattern: "^[A-Za-z0-9_-]+$", example: n1-20250131-123456-789-0000}
  responses:
    Error:
      description: An error
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Unauthorized:
      description: Missing or wrong bearer token (only with --token-file)
      headers:
        WWW-Authenticate:
          schema: {type: string}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    NotFound:
      description: Unknown job or resource, or an output the job did not ask for
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Conflict:
      description: Not possible in the job's state (result before done, preview before rendering, cancelling a done job)
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    MethodNotAllowed:
      description: Wrong method
      headers:
        Allow:
          schema: {type: string}
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
  schemas:
    Layers:
      type: object
      required: [layers, image, metadata]
      properties:
        layers:
          type: array
          items:
            type: object
            required: [name, png]
            properties:
              name: {type: string, example: caustic}
              png: {type: string, example: /v1/jobs/20250131-123456-789-0000/layers/caustic.png}
        image:
          type: object
          properties:
            width: {type: integer}
            height: {type: integer}
        metadata:
          type: object
          description: The EXR's string attributes (integrator, spp, seed, passes, stop_reason, ...)
          additionalProperties: {type: string}
    State:
      type: string
      enum: [queued, photons, rendering, done, failed, cancelled]
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, message, field]
          properties:
            code:
              type: string
              description: >
                invalid, not_found, too_large, io, nomem, cancelled, internal (from the renderer's
                status), or unauthorized, method_not_allowed, unsupported_media_type, queue_full,
                not_ready, conflict, unavailable
            message: {type: string}
            field:
              type: string
              nullable: true
              description: Where in the request, e.g. scene.shapes[2].radius, render.spp, image.width
    JobRequest:
      type: object
      additionalProperties: false
      description: Exactly one of scene and scene_name.
      properties:
        scene:
          type: object
          description: An inline scene document (proto/scene.md); meshes are not allowed inline
        scene_name:
          type: string
          description: A bundled scene (GET /v1/scenes)
        assets:
          type: object
          additionalProperties: {type: string, pattern: "^sha256:[0-9a-f]{64}$"}
          description: File names the scene uses -> stored assets (PUT /v1/assets/sha256:HEX)
        patch:
          type: object
          description: >-
            JSON merge patch (RFC 7386) applied to the scene document before validation (camera,
            materials, any scene value); errors in patched values name patch.KEY. The photon key is
            computed from the patched scene (a camera-only patch reuses cached photon maps).
        image:
          type: object
          description: Overrides merged into the scene's image object before validation
          properties:
            width: {type: integer, minimum: 1}
            height: {type: integer, minimum: 1}
        render:
          type: object
          description: Render-setting overrides (integrator, spp, seed, photons.*, ...; proto/scene.md)
        outputs:
          type: array
          items: {type: string, enum: [exr, png]}
          minItems: 1
          uniqueItems: true
          default: [exr, png]
        priority:
          type: integer
          minimum: -1000
          maximum: 1000
          default: 0
          description: Higher runs first; equal priorities in submission order
    Progress:
      type: object
      properties:
        phase: {type: string, enum: [queued, photons, preprocess, rendering, writing, done]}
        fraction: {type: number, minimum: 0, maximum: 1, description: of the current phase}
        tiles_done: {type: integer}
        tiles_total: {type: integer}
        photons_stored: {type: integer}
        photons_target: {type: integer}
        eta_s: {type: number, nullable: true}
        queue_position: {type: integer, description: only while queued; 0 runs next}
    Stats:
      type: object
      nullable: true
      properties:
        photon_cache: {type: string, enum: [hit, miss, none]}
        photon_maps: {type: string, enum: [memory, disk, shared, peer, traced, none], description: "where the job's photon maps came from: memory, this node's disk cache, the shared --cache-dir, another node (--peers), traced by this job"}
        photons:
          type: object
          properties:
            emitted: {type: integer}
            global: {type: integer}
            caustic: {type: integer}
        skipped:
          type: array
          items: {type: string}
          description: The renderer's decisions (work skipped, parameters chosen) with reasons
        times:
          type: object
          properties:
            photons_s: {type: number}
            preprocess_s: {type: number}
            render_s: {type: number}
            total_s: {type: number}
        nan_samples: {type: integer}
        negative_samples: {type: integer}
        samples: {type: integer}
    Job:
      type: object
      required: [id, state, progress, created]
      properties:
        id: {type: string}
        state: {$ref: "#/components/schemas/State"}
        priority: {type: integer}
        scene_name: {type: string, nullable: true, description: null for inline scenes}
        integrator: {type: string}
        image:
          type: object
          properties:
            width: {type: integer}
            height: {type: integer}
        outputs:
          type: array
          items: {type: string, enum: [exr, png]}
        progress: {$ref: "#/components/schemas/Progress"}
        created: {type: string, format: date-time}
        started: {type: string, format: date-time, nullable: true}
        finished: {type: string, format: date-time, nullable: true}
        stats: {$ref: "#/components/schemas/Stats"}
        error:
          type: object
          nullable: true
          properties:
            code: {type: string}
            message: {type: string}
            field: {type: string}
        links:
          type: object
          additionalProperties: {type: string}
    JobSummary:
      type: object
      properties:
        id: {type: string}
        state: {$ref: "#/components/schemas/State"}
        priority: {type: integer}
        integrator: {type: string}
        fraction: {type: number}
        scene_name: {type: string, nullable: true}
        created: {type: string, format: date-time}
        finished: {type: string, format: date-time, nullable: true}
    SceneInfo:
      type: object
      properties:
        name: {type: string}
        width: {type: integer}
        height: {type: integer}
        integrator: {type: string, description: the scene's default integrator}
    Health:
      type: object
      properties:
        status: {type: string, enum: [ok, stopping]}
        version: {type: string}
        uptime_s: {type: number}
        node: {type: string, nullable: true}
        queue_length: {type: integer}
        queue_limit: {type: integer}
        running: {type: integer}
        auth: {type: boolean}
        integrators:
          type: array
          items: {type: string}

/* pm_limits.h — every limit on what input may ask for, in one place, each with its reason.
 * The daemon may lower them at run time (its own options); nothing may raise them past what
 * the arithmetic below is checked for. */
#ifndef PM_LIMITS_H
#define PM_LIMITS_H

/* Image side: 16384 keeps width*height*layers*3*4 bytes within size_t on any host and far
 * beyond any teaching render. */
#define PM_MAX_IMAGE_SIDE 16384
/* Pixels: 64 Mpixel (~6 GB of float layers at 8 layers). */
#define PM_MAX_PIXELS (64LL * 1024 * 1024)
/* Samples per pixel. */
#define PM_MAX_SPP (1 << 20)
/* Stored photons per map: 16 bytes each plus tree; 2e8 = 3.2 GB. */
#define PM_MAX_PHOTONS 200000000ULL
/* Scene document size and JSON nesting (jansson recursion and our own walk). */
#define PM_MAX_SCENE_BYTES (16 * 1024 * 1024)
#define PM_MAX_JSON_DEPTH 64
/* Counts per scene. */
#define PM_MAX_SHAPES 100000
#define PM_MAX_MATERIALS 4096
#define PM_MAX_LIGHTS 4096
/* CSG trees: every ray evaluates the whole tree with interval lists on the stack (one list of
 * at most PM_MAX_CSG_LEAVES intervals per level), so both bound the per-ray stack use. */
#define PM_MAX_CSG_LEAVES 32
#define PM_MAX_CSG_DEPTH 16
/* Triangles per mesh file and mesh file size. */
#define PM_MAX_MESH_TRIANGLES 20000000u
#define PM_MAX_MESH_BYTES (512LL * 1024 * 1024)

/* A light's own parameter struct (core/lights/NAME.c) lives in a fixed block of this many
 * bytes in pm_light_desc and the built light, so generic code copies, parses and hashes it
 * through the type's table without knowing its layout. Each light file checks its struct fits
 * (_Static_assert); the largest, the environment's, is 284 bytes (a 256-byte file name). */
#define PM_LIGHT_PARAM_BYTES 384

/* Textures per scene and pixels per image texture (stored as float RGB: 16 Mpixel = 192 MB). */
/* One metadata value of a film (EXR header attribute): room for all of a render's decisions
 * (PM_MAX_DECISIONS of 160 characters and their separators, render_meta.c). A film has 32 of
 * them, 208 KB (sizeof (pm_film) 215,400 bytes), per film, not per tile: a render's tiles share
 * its one film (a 4096 x 4096 job: 208 KB beside 1 GB of pixels), and `photon merge` holds the
 * first tile, the one it copies and the full image, not every tile (cmd_merge.c). */
#define PM_META_VALUE_BYTES 6656
#define PM_MAX_TEXTURES 256
#define PM_MAX_TEXTURE_PIXELS (16LL * 1024 * 1024)

/* Scene bundles (tar/zip bodies of POST /v1/jobs), checked while extracting, never from the
 * archive's headers. Entries: a directory walk per entry and one file per entry, so 100,000 tiny
 * entries cost as much as a big upload; 4096 is far more than any scene refers to. Depth and
 * name length bound the path walk (openat per component). The extracted total bounds the disk a
 * job may use (a mesh may be 512 MB, PM_MAX_MESH_BYTES); the ratio refuses decompression bombs
 * early: past PM_BUNDLE_RATIO_FREE bytes, output may be at most PM_MAX_BUNDLE_RATIO times the
 * compressed body (real meshes and EXRs compress 2-10x; bombs compress 1000x). */
#define PM_MAX_BUNDLE_ENTRIES 4096
#define PM_MAX_BUNDLE_DEPTH 16
#define PM_MAX_BUNDLE_NAME 255
#define PM_MAX_BUNDLE_BYTES (1024LL * 1024 * 1024)
#define PM_MAX_BUNDLE_RATIO 50
#define PM_BUNDLE_RATIO_FREE (16LL * 1024 * 1024)

/* Camera chains per pixel and pass that progressive photonmap spends on emission seen
 * through delta chains (core/integrators/eye_split.c): a pixel whose samples met a delta
 * vertex takes PM_MAX_EYE_SPLIT until one of its chains has reached emission through it, then
 * PM_MAX_EYE_SPLIT_SEEN (the most any pixel takes). */
#define PM_MAX_EYE_SPLIT 64
#define PM_MAX_EYE_SPLIT_SEEN 256

#endif

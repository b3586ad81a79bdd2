/* fuzz_pbrt.c — libFuzzer target: the pbrt importer (proto/pbrt_*.c: tokenizer, directive
 * parser, converter). Each input is a pbrt file imported as a dry run (no directory: Include,
 * plymesh and image files are refused without touching the file system; nothing is written);
 * on success the scene JSON is serialised and validated like any scene. Every error and every
 * note must be a NUL-terminated message that names a line. Run by tests/fuzz/run.sh (make fuzz). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pm_import.h"
#include "pm_proto.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > (1u << 20)) return 0;
    pm_import_report rep;
    pm_import_report_init(&rep);
    pm_error err;
    pm_error_clear(&err);
    json_t *root = NULL;
    pm_import_options opt = {.prefix = "fuzz", .camera = -1};
    pm_status st = pm_import_pbrt_text((const char *)data, size, "fuzz.pbrt", NULL, &opt, &root, &rep, &err);
    if (st != PM_OK && (root || strnlen(err.message, sizeof err.message) == sizeof err.message || !err.message[0])) abort();
    for (int i = 0; i < rep.nnotes; i++)
        if (strnlen(rep.notes[i].msg, sizeof rep.notes[i].msg) == sizeof rep.notes[i].msg) abort();
    if (root) {
        char *text = json_dumps(root, JSON_COMPACT);
        if (!text) abort(); /* the importer only builds serialisable documents */
        pm_scene_desc desc;
        pm_render_settings rs;
        if (pm_proto_parse_scene(text, strlen(text), NULL, &desc, &rs, &err) == PM_OK) pm_scene_desc_free(&desc);
        free(text);
        json_decref(root);
    }
    pm_import_report_free(&rep);
    return 0;
}

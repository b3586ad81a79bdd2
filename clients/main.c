/* main.c — `photon`: the command-line entry point. Owns the table of subcommands and the usage
 * text: local rendering and comparison (render, diff), the daemon's client side (submit,
 * status, wait, fetch, cancel, list), and the format tools (integrators, schema, docs, import). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "pm_proto.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: photon COMMAND [options]\n"
            "\n"
            "local commands:\n"
            "  render SCENE.json|.pbrt|.gltf|.glb -o OUT.exr [--png OUT.png] [--integrator NAME] [--spp N]\n"
            "         [--threads N] [--seed N] [--set key.path=value]... [--split I/N] [--half]\n"
            "         [--quiet] [--maps MAPS.pmaps]\n"
            "                      render locally, without a daemon (--split: band I of N only;\n"
            "                      --maps: use the photon maps of `photon photons`, exit 2 if they\n"
            "                      were built for another scene or other settings)\n"
            "  photons SCENE.json -o MAPS.pmaps [--integrator NAME] [--seed N] [--set k=v]...\n"
            "                      trace the photon maps only and write them (a farm's photon pass)\n"
            "  diff A B [--layer NAME] [--max-rmse X] [--max-relmse X] [--max-pixel-fail F]\n"
            "       [--tolerance T] [--diff-png OUT.png] [--json]\n"
            "                      compare an image with a reference (exit 3 over a threshold)\n"
            "  import SCENE.pbrt|SCENE.gltf|SCENE.glb -o OUT.json [--strict] [--camera N]\n"
            "                      convert a pbrt or glTF scene (render also takes them directly)\n"
            "  merge -o FULL.exr TILE.exr... [--half]\n"
            "                      assemble region/split renders (farm tiles) into the full image\n"
            "  integrators         list the integrators\n"
            "  schema              print the scene format's JSON Schema (proto/scene.schema.json)\n"
            "  docs                print the parameter tables of proto/scene.md\n"
            "\n"
            "daemon commands (photond, see proto/api.md):\n"
            "  submit SCENE.json|--scene-name NAME [--set key.path=value]... [--integrator NAME]\n"
            "         [--spp N] [--seed N] [--priority P] [--wait] [--timeout S] [-o OUT.exr]\n"
            "         [--png OUT.png] [--quiet]\n"
            "                      submit a job and print its id; --wait (implied by -o/--png)\n"
            "                      shows its progress and fetches the results\n"
            "  status ID           the job's state, progress, stats and error\n"
            "  wait ID [--timeout S] [--quiet]\n"
            "                      follow the job until it ends (exit 1 if it failed)\n"
            "  fetch ID -o OUT.exr|OUT.png [--png OUT.png]\n"
            "                      download a finished job's result\n"
            "  cancel ID           cancel a queued or running job\n"
            "  list [--state STATE] [--limit N]\n"
            "                      the daemon's jobs, newest first\n"
            "  every daemon command takes --server URL (default $PHOTON_SERVER or\n"
            "  http://127.0.0.1:8080), --token-file F (default $PHOTON_TOKEN_FILE: a bearer token\n"
            "  on its first line) and --json (print the daemon's JSON as is)\n"
            "\n"
            "exit codes: 0 ok; 1 failed render or job, I/O, server or connection error; 2 usage or\n"
            "invalid input (also a request the daemon rejected: 400, 401, 404, 413); 3 regression\n"
            "threshold exceeded (photon diff)\n");
}

static int cmd_schema(int argc, char **argv)
{
    pm_proto_write_schema(stdout);
    return PM_EXIT_OK;
}

static int cmd_docs(int argc, char **argv)
{
    pm_proto_write_docs(stdout);
    return PM_EXIT_OK;
}

static int cmd_integrators(int argc, char **argv)
{
    for (const char *const *n = pm_integrator_names(); *n; n++) printf("%s\n", *n);
    return PM_EXIT_OK;
}

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
} commands[] = {
    {"render", pm_cmd_render},   {"diff", pm_cmd_diff},     {"submit", pm_cmd_submit},
    {"status", pm_cmd_status},   {"wait", pm_cmd_wait},     {"fetch", pm_cmd_fetch},
    {"cancel", pm_cmd_cancel},   {"list", pm_cmd_list},     {"integrators", cmd_integrators},
    {"schema", cmd_schema},      {"docs", cmd_docs},        {"merge", pm_cmd_merge},    {"import", pm_cmd_import},
    {"photons", pm_cmd_photons},
};

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "help") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? PM_EXIT_USAGE : PM_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(argv[1], commands[i].name) == 0) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "photon: unknown command \"%s\"\n", argv[1]);
    usage(stderr);
    return PM_EXIT_USAGE;
}

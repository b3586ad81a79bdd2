/* main.c — `photon`: the command-line entry point; dispatches to the subcommands. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "pm_proto.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: photon COMMAND [options]\n"
            "\n"
            "commands:\n"
            "  render SCENE.json -o OUT.exr [--png OUT.png] [--integrator NAME] [--spp N]\n"
            "         [--threads N] [--seed N] [--set key.path=value]... [--quiet]\n"
            "                      render locally, without a daemon\n"
            "  diff A B [--layer NAME] [--max-rmse X] [--max-relmse X] [--max-pixel-fail F]\n"
            "       [--tolerance T] [--diff-png OUT.png] [--json]\n"
            "                      compare an image with a reference (exit 3 over a threshold)\n"
            "  integrators         list the integrators\n"
            "  schema              print the scene format's JSON Schema (proto/scene.schema.json)\n"
            "  docs                print the parameter tables of proto/scene.md\n"
            "\n"
            "exit codes: 0 ok, 1 failed, 2 usage or invalid input, 3 regression threshold exceeded\n");
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? PM_EXIT_USAGE : PM_EXIT_OK;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "render") == 0) return pm_cmd_render(argc - 1, argv + 1);
    if (strcmp(cmd, "diff") == 0) return pm_cmd_diff(argc - 1, argv + 1);
    if (strcmp(cmd, "schema") == 0) {
        pm_proto_write_schema(stdout);
        return PM_EXIT_OK;
    }
    if (strcmp(cmd, "docs") == 0) {
        pm_proto_write_docs(stdout);
        return PM_EXIT_OK;
    }
    if (strcmp(cmd, "integrators") == 0) {
        for (const char *const *n = pm_integrator_names(); *n; n++) printf("%s\n", *n);
        return PM_EXIT_OK;
    }
    fprintf(stderr, "photon: unknown command \"%s\"\n", cmd);
    usage(stderr);
    return PM_EXIT_USAGE;
}

/* fuzz_bundle.c — libFuzzer target: the scene-bundle reader (server/bundle.c, libarchive) on
 * arbitrary bytes, as h_submit runs it on a tar/zip body: pm_bundle_extract into a fresh
 * directory. Invariants checked on every input: the reader returns (no crash, no sanitizer
 * report), the directory holds only regular files and directories (no links, devices, FIFOs),
 * nothing appears next to it (no write outside the job's directory), and the extracted total
 * stays within PM_MAX_BUNDLE_BYTES. */
#include <dirent.h>
#include <ftw.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bundle.h"
#include "pm_limits.h"

static char base[4096];
static long long total;

static int visit(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)path;
    (void)ftw;
    if (flag == FTW_SL || flag == FTW_SLN || (!S_ISREG(sb->st_mode) && !S_ISDIR(sb->st_mode)))
        abort(); /* only regular files and directories may be written */
    if (S_ISREG(sb->st_mode))
        total += (long long)sb->st_size;
    return 0;
}

static int entries_in(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    if (d)
        closedir(d);
    return n;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    snprintf(base, sizeof base, "%s/photond-fuzz-bundle-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(base))
        abort();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/job", base);
    if (mkdir(dir, 0755) != 0)
        abort();
    pm_error err;
    memset(&err, 0, sizeof err);
    pm_status s = pm_bundle_extract(data, size, dir, &err);
    if (s != PM_OK && !err.message[0])
        abort(); /* every refusal says why */
    total = 0;
    nftw(dir, visit, 16, FTW_PHYS);
    if (total > PM_MAX_BUNDLE_BYTES)
        abort();
    if (entries_in(base) != 1)
        abort(); /* something was written next to the job's directory */
    pm_bundle_remove(dir);
    if (entries_in(base) != 0)
        abort();
    return 0;
}

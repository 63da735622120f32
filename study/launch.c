/* launch.c: fork, exec /proc/self/exe with the log as its output, wait, measure. */
#define _XOPEN_SOURCE 700
#include "launch.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "clock.h"

#define MAX_ARGS 512

static volatile sig_atomic_t got_signal;
static volatile pid_t running; /* the child being waited for, else 0 */

/* Notes the signal and passes it on to the child (which a Ctrl-C at the terminal reaches
 * anyway; a second one only sets its stop flag again). */
static void note_signal(int sig)
{
    got_signal = 1;
    if (running > 0)
        kill(running, sig);
}

/* Copies s into d (n bytes), cut short if need be, without a leading "rupert: ". */
static void copy_line(char *d, size_t n, const char *s)
{
    if (!strncmp(s, "rupert: ", 8))
        s += 8;
    size_t l = strlen(s);
    if (l >= n)
        l = n - 1;
    memcpy(d, s, l);
    d[l] = '\0';
}

/* The first error line of the log ("rupert: error [ID]: ..."), else its last line. */
static void first_error(const char *log, char *out, size_t n)
{
    out[0] = '\0';
    FILE *f = fopen(log, "r");
    if (!f)
        return;
    char line[2048], last[2048] = "";
    bool found = false;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (!line[0])
            continue;
        if (!found && strstr(line, "error")) {
            copy_line(out, n, line);
            found = true;
        }
        snprintf(last, sizeof last, "%s", line);
    }
    fclose(f);
    if (!found)
        copy_line(out, n, last);
}

/* The id of an error line "error [ID]: ...", or fallback. */
static err_code line_code(const char *line, err_code fallback)
{
    if (strncmp(line, "error [", 7))
        return fallback;
    const char *id = line + 7, *end = strchr(id, ']');
    for (int c = 1; end && c < ERR_COUNT; c++)
        if (strlen(err_name((err_code)c)) == (size_t)(end - id) && !strncmp(err_name((err_code)c), id, (size_t)(end - id)))
            return (err_code)c;
    return fallback;
}

const char *launch_message(const launch_result *res)
{
    if (res->code == ERR_OK || strncmp(res->error, "error [", 7))
        return res->error;
    const char *end = strchr(res->error, ']');
    return end && end[1] == ':' ? end + 2 + (end[2] == ' ') : res->error;
}

err_code launch_run(const char *const *args, const char *log, launch_result *res, err_t *e)
{
    memset(res, 0, sizeof *res);
    const char *argv[MAX_ARGS + 2];
    int n = 0;
    argv[n++] = "rupert";
    for (; args[n - 1]; n++) {
        if (n > MAX_ARGS)
            return err_set(e, ERR_INTERNAL, "a child run with more than %d arguments", MAX_ARGS);
        argv[n] = args[n - 1];
    }
    argv[n] = NULL;
    int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0)
        return err_set(e, ERR_IO, "cannot write %s: %s", log, strerror(errno));
    fflush(NULL);
    double t0 = clock_seconds();
    pid_t pid = fork();
    if (pid < 0) {
        close(fd);
        return err_set(e, ERR_IO, "cannot start a run: %s", strerror(errno));
    }
    if (pid == 0) {
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
        execv("/proc/self/exe", (char *const *)argv);
        fprintf(stderr, "rupert: error [IO]: cannot run /proc/self/exe: %s\n", strerror(errno));
        _exit(127);
    }
    close(fd);
    struct sigaction sa, oi, ot;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = note_signal;
    sigemptyset(&sa.sa_mask);
    got_signal = 0;
    running = pid;
    sigaction(SIGINT, &sa, &oi);
    sigaction(SIGTERM, &sa, &ot);
    int st = 0;
    struct rusage ru;
    memset(&ru, 0, sizeof ru);
    while (wait4(pid, &st, 0, &ru) < 0 && errno == EINTR)
        ;
    running = 0;
    sigaction(SIGINT, &oi, NULL);
    sigaction(SIGTERM, &ot, NULL);
    res->interrupted = got_signal != 0;
    res->wall_s = clock_seconds() - t0;
    res->peak_MB = (double)ru.ru_maxrss / 1024.0; /* kilobytes on Linux */
    if (WIFEXITED(st)) {
        res->exit_status = WEXITSTATUS(st);
    } else {
        res->killed = true;
        res->exit_status = 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    }
    if (res->exit_status) {
        first_error(log, res->error, sizeof res->error);
        res->code = line_code(res->error, res->exit_status == 2 && !res->killed ? ERR_CLI : ERR_INTERNAL);
    }
    return ERR_OK;
}

/* The checks of the wrapper's C tests (test_wrapper.c, test_wrapper_time.c): EXPECT counts a
 * failure and prints the line, STATUS checks a call's status and that the logger's last message
 * names ``text``. The including file defines ``static int failures`` and ``static char last[]``
 * (the logger writes the last message there). */
#ifndef VBI_TEST_EXPECT_H
#define VBI_TEST_EXPECT_H

#include <stdio.h>
#include <string.h>

#define EXPECT(cond, ...)                          \
    do {                                           \
        if (!(cond)) {                             \
            printf("FAIL line %d: ", __LINE__);    \
            printf(__VA_ARGS__);                   \
            printf(" (last message: %s)\n", last); \
            failures++;                            \
        }                                          \
    } while (0)

#define STATUS(call, want, text)                                                             \
    do {                                                                                     \
        last[0] = '\0';                                                                      \
        fmi2Status st_ = (call);                                                             \
        EXPECT(st_ == (want), "%s returned %d, expected %d", #call, (int)st_, (int)(want));  \
        if ((text)[0])                                                                       \
            EXPECT(strstr(last, (text)) != NULL, "%s: message without '%s'", #call, (text)); \
    } while (0)

#endif

/*
 * Test only: a bcryptprimitives.dll with the one function Rust's std imports from it,
 * ProcessPrng (Windows 10 and later have it; wine 8, the wine64 of Debian 12, does not), made
 * of BCryptGenRandom, which wine has. tests/python/test_platforms.py builds it with mingw and
 * puts it beside the test program, where the FMU's DLL finds it under wine. It is never
 * shipped: on Windows the system's own bcryptprimitives.dll is used.
 *
 *   x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll bcryptprimitives.c \
 *       bcryptprimitives.def -lbcrypt
 */
#include <windows.h>
#include <bcrypt.h>

BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    while (size > 0) {
        ULONG chunk = size > 0x7fffffff ? 0x7fffffff : (ULONG)size;
        if (BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) {
            return FALSE;
        }
        data += chunk;
        size -= chunk;
    }
    return TRUE;
}

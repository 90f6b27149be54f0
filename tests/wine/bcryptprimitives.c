/* TEST-ONLY stand-in for bcryptprimitives.dll, which Wine 8 does not have (Windows 10 and later
 * do). Rust's std imports ProcessPrng from it (random keys of HashMap). tests/wine/run.py builds
 * this DLL next to the Windows test master only; it is never packed into an FMU.
 * ProcessPrng is implemented with bcrypt's BCryptGenRandom, which Wine provides. */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (BCryptGenRandom(NULL, data, n, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}

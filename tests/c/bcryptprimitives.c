/* A test-only stand-in for Windows' bcryptprimitives.dll, for wine 8.0, which lacks it.
 *
 * Rust's standard library (1.78 and later) takes its random bytes (the seeds of HashMap's
 * hasher) from ProcessPrng in bcryptprimitives.dll, which every Windows from 10 on has, so
 * tether.dll imports it and cannot load without it. Wine 8.0 has no such DLL: the wine test
 * (tests/python/test_platforms.py) builds this one with mingw-w64 and puts it beside the
 * importer it runs. It is never part of the FMU. ProcessPrng here fills the buffer from
 * RtlGenRandom (advapi32's SystemFunction036), which wine has.
 */
#include <windows.h>
#define SystemFunction036 NTAPI SystemFunction036
#include <ntsecapi.h>
#undef SystemFunction036

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    while (size > 0) {
        ULONG n = size > 0x40000000 ? 0x40000000 : (ULONG)size;
        if (!RtlGenRandom(data, n)) {
            return FALSE;
        }
        data += n;
        size -= n;
    }
    return TRUE;
}

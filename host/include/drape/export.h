/* DRAPE_API marks what libdrape.so exports. The library is compiled with hidden
 * visibility, so a function, class or exception type of a public header that a program
 * calls, constructs or catches must carry it; everything else stays inside the library.
 * Plain C, so that drape_c.h can use it too. */
#ifndef DRAPE_EXPORT_H
#define DRAPE_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define DRAPE_API __attribute__((visibility("default")))
#else
#define DRAPE_API
#endif

#endif /* DRAPE_EXPORT_H */

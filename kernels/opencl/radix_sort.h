/* The OpenCL radix sort's shape (radix_sort.cl), plain C: embedded before radix_sort.cl
 * and included by the OpenCL adapter, which launches its passes. */
#ifndef DR_RADIX_SORT_H
#define DR_RADIX_SORT_H

#define DR_RS_BITS 4    /* digit width: one pass per 4 bits of the keys */
#define DR_RS_BUCKETS 16
#define DR_RS_WG 128    /* work-group size of every pass */
#define DR_RS_IPT 8     /* entries a work item owns */
#define DR_RS_BLOCK (DR_RS_WG * DR_RS_IPT) /* entries a group owns */

#endif

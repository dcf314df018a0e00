/* One cable's compression episode in progress, as the Plant and PlantReduced models keep it in
   their ModelState (plain data: part of a saved FMU state); plant_params.h's ql_note_compression
   reports the episodes. Apart from plant_params.h so that the models' state headers can hold it. */
#ifndef QL_CABLE_COMPRESSION_H
#define QL_CABLE_COMPRESSION_H

typedef struct {
    int pushing;                /* in compression at the last publish */
    double since;               /* when the episode began */
    double worst;               /* the most negative tension since */
} CompressionEpisode;

#endif

# The slurm executor against a real single-node Slurm (slurm-wlm, munge) on
# localhost, started by deploy/slurm/single-node-cluster.sh as a ctest
# fixture. No cluster, no pass: if Slurm cannot start, the fixture and every
# test here fail (they never skip).
# one cluster per machine (its ports are fixed): the script's default dir
set(SEGFILL_SLURM_DIR /tmp/segfill-slurm)
add_test(NAME slurm_cluster_start
         COMMAND ${PROJECT_SOURCE_DIR}/deploy/slurm/single-node-cluster.sh start ${SEGFILL_SLURM_DIR})
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP slurm_cluster LABELS slurm
                     TIMEOUT 120)
# and stopped after the last test that needs it: ctest leaves no daemons behind
add_test(NAME slurm_cluster_stop
         COMMAND ${PROJECT_SOURCE_DIR}/deploy/slurm/single-node-cluster.sh stop ${SEGFILL_SLURM_DIR})
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP slurm_cluster LABELS slurm
                     TIMEOUT 60)

add_executable(segfill_slurm_tests slurm_daemon_test.cc)
target_link_libraries(segfill_slurm_tests PRIVATE segfill_test_daemon segfill_store segfill_engine
                      SQLite::SQLite3 GTest::gtest_main segfill_warnings)
target_compile_definitions(segfill_slurm_tests PRIVATE SEGFILL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(segfill_slurm_tests
                     PROPERTIES TIMEOUT 240 LABELS slurm FIXTURES_REQUIRED slurm_cluster
                     ENVIRONMENT "SLURM_CONF=${SEGFILL_SLURM_DIR}/slurm.conf")

# The executor's decisions against a scripted cluster: no Slurm needed.
add_executable(segfill_slurm_unit_tests slurm_executor_test.cc)
target_link_libraries(segfill_slurm_unit_tests PRIVATE segfill_slurm GTest::gtest_main
                      segfill_warnings)
gtest_discover_tests(segfill_slurm_unit_tests PROPERTIES TIMEOUT 60 LABELS slurm)

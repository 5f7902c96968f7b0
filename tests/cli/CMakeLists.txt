# End-to-end tests of ultramesh-cli (label cli). Counts come from ../shared/tools/count_series.py
# where Python is there; the check script compares the JSON of `info --json` with it.
set(CLI $<TARGET_FILE:ultramesh-cli>)
set(DATA ${ULTRAMESH_SHARED_DATA})

add_test(NAME cli.help COMMAND ${CLI} --help)
set_tests_properties(cli.help PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "info.*phantom.*convert.*pipeline")

add_test(NAME cli.info_json_demo COMMAND ${CLI} info --json ${ULTRAMESH_SHARED_DOCS}/format-examples/reconstruct/demo.ser)
set_tests_properties(cli.info_json_demo PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "\"sections\": 2,.*\"objects\": 1,.*\"contours\": 2,.*\"points\": 8,.*\"units\": \"microns\".*\"z_min\": 0.05.*\"z_max\": 0.1.*\"skipped\": 2")

add_test(NAME cli.bad_input_message COMMAND ${CLI} info ${CMAKE_CURRENT_SOURCE_DIR}/../data/fuzz_corpus/huge_sizes.nrrd)
set_tests_properties(cli.bad_input_message PROPERTIES LABELS cli WILL_FAIL FALSE
  PASS_REGULAR_EXPRESSION "error: .*huge_sizes.nrrd")

add_test(NAME cli.missing_file COMMAND ${CLI} info /nonexistent/series.ser)
set_tests_properties(cli.missing_file PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "error: /nonexistent/series.ser: no such file")

find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SYSTEM_PYTHON AND EXISTS ${DATA}/reconstruct)
  add_test(NAME cli.info_counts_all_shared_series
           COMMAND ${SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_info_counts.py ${CLI} ${DATA}
                   ${ULTRAMESH_SHARED_DATA}/../tools/count_series.py)
  set_tests_properties(cli.info_counts_all_shared_series PROPERTIES LABELS cli TIMEOUT 300)
endif()

add_test(NAME cli.pipeline_sample
         COMMAND ${CMAKE_COMMAND} -DCLI=${CLI} -DIN=${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/pipeline_out -P ${CMAKE_CURRENT_SOURCE_DIR}/run_pipeline.cmake)
set_tests_properties(cli.pipeline_sample PROPERTIES LABELS cli)

add_test(NAME cli.phantom_deterministic
         COMMAND ${CMAKE_COMMAND} -DCLI=${CLI} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/phantom_det
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/phantom_deterministic.cmake)
set_tests_properties(cli.phantom_deterministic PROPERTIES LABELS cli)

# verify: a watertight shared mesh passes (exit 0); a broken neuropil mesh fails (exit 1) with
# its problem named. The shell prints the exit status so that the regex can check it.
if(EXISTS ${DATA}/meshes/watertight/elk.off)
  add_test(NAME cli.verify_watertight COMMAND ${CLI} -q verify ${DATA}/meshes/watertight/elk.off)
  set_tests_properties(cli.verify_watertight PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "PASS .*elk.off.*closed=yes manifold=yes oriented=yes self-intersections=0 genus=1.*verdict: PASS")
endif()
find_program(SYSTEM_SH NAMES sh)
if(SYSTEM_SH AND EXISTS ${DATA}/meshes/neuropil_kinney/meshheal/a001.mesh)
  add_test(NAME cli.verify_broken_neuropil
           COMMAND ${SYSTEM_SH} -c "\"$0\" -q verify \"$1\"; echo \"exit status $?\""
                   ${CLI} ${DATA}/meshes/neuropil_kinney/meshheal/a001.mesh)
  set_tests_properties(cli.verify_broken_neuropil PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "FAIL .*a001.mesh.*problem: [0-9]+ boundary edges.*verdict: FAIL.*exit status 1")
endif()
if(SYSTEM_SH)
  add_test(NAME cli.verify_unreadable
           COMMAND ${SYSTEM_SH} -c "\"$0\" -q verify \"$1\"; echo \"exit status $?\""
                   ${CLI} /nonexistent/mesh.obj)
  set_tests_properties(cli.verify_unreadable PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "exit status 2")
endif()

# The application opens the sample and writes a screenshot (label gui; needs xvfb-run).
find_program(XVFB_RUN xvfb-run)
if(TARGET ultramesh AND XVFB_RUN)
  add_test(NAME gui.open_sample_screenshot
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1600x1000x24" $<TARGET_FILE:ultramesh>
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser --section 20 --reconstruct
                   --screenshot ${CMAKE_CURRENT_BINARY_DIR}/gui_sample.png)
  set_tests_properties(gui.open_sample_screenshot PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "saved .*gui_sample.png")
endif()

# A header stating an absurd slice is refused before any buffer is allocated (it once zero-filled
# 20 GB first).
add_test(NAME cli.huge_slice_refused COMMAND ${CLI} info ${CMAKE_CURRENT_SOURCE_DIR}/../data/fuzz_corpus/huge_slice_gzip.nrrd)
set_tests_properties(cli.huge_slice_refused PROPERTIES LABELS cli TIMEOUT 20
  PASS_REGULAR_EXPRESSION "huge_slice_gzip.nrrd:4: a z slice of 100000 x 100000 pixels is larger")

# Every object of every shared real series reconstructs and certifies, contours included, and
# the written meshes re-verify against the series (issue 3's "done when").
if(SYSTEM_SH)
  set(REAL_SERIES
    "calibration|reconstruct/pyrecon_test_series/calibrationTool/calibration.ser"
    "excel|reconstruct/pyrecon_test_series/excelTool/excel.ser"
    "curation_distant|reconstruct/pyrecon_test_series/curationTool/distant/distant.ser"
    "curation_duplicate|reconstruct/pyrecon_test_series/curationTool/duplicate/duplicate.ser"
    "curation_reverse|reconstruct/pyrecon_test_series/curationTool/reverse/reverse.ser"
    "merge1|reconstruct/pyrecon_test_series/mergeTool/1/merge.ser"
    "merge2|reconstruct/pyrecon_test_series/mergeTool/2/merge.ser"
    "mito9|reconstruct/mesh_tools_misc/Mito9_series/mito9.ser"
    "ben_scholl|reconstruct/mesh_tools_misc/ben_scholl_model/ben_scholl_model.ser"
    "ben_scholl_interp|reconstruct/mesh_tools_misc/ben_scholl_model_interp/ben_scholl_model_interp.ser"
    "mystery2|reconstruct/synapseweb_small/Mystery-Object-2/mystery2.ser"
    "bezier_bunny|reconstruct/synapseweb_small/Mystery-Object-2/bezier_bunny.ser"
    "cube_ideal|reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Ideal.ser"
    "organelle|reconstruct/synapseweb_small/Reconstruct-experiments/organelle_series/calibrated_organelle.ser"
    "jser_class|pyreconstruct_jser/class_series.jser"
    "jser_shapes1|pyreconstruct_jser/shapes1.jser"
    "jser_shapes2|pyreconstruct_jser/shapes2.jser"
    "pinky40|labels/pinky40_cutout/connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.nhdr"
    "gala_train|labels/gala_fibsem/train-gt.gzip.h5|--hdf5-dataset|stack"
    "gala_test|labels/gala_fibsem/test-gt.gzip.h5|--hdf5-dataset|stack")
  foreach(entry IN LISTS REAL_SERIES)
    string(REPLACE "|" ";" parts "${entry}")
    list(POP_FRONT parts label path)
    add_test(NAME cli.reconstruct_real.${label}
             COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/reconstruct_and_verify.sh ${CLI}
                     ${DATA}/${path} ${CMAKE_CURRENT_BINARY_DIR}/real_${label} ${parts})
    set_tests_properties(cli.reconstruct_real.${label} PROPERTIES LABELS cli TIMEOUT 600
                         SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "all objects certified and re-verified")
  endforeach()
endif()

# The app reconstructs the sample, selects d01 and writes its Measurements panel: the figures
# must be the ones the CLI reports for the same object.
if(TARGET ultramesh AND XVFB_RUN AND SYSTEM_SH)
  add_test(NAME gui.measurements_match_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_measurements.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_measure)
  set_tests_properties(gui.measurements_match_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 180
                       PASS_REGULAR_EXPRESSION "measurements match")
endif()

# The sample phantom has 3 deliberately overlapping pairs: reconstructed one object at a time,
# the forest certificate must find exactly those 3 pairs (meshcheck agrees) and fail.
if(SYSTEM_SH)
  add_test(NAME cli.forest_certificate_sample
           COMMAND ${SYSTEM_SH} -c "\"$0\" -q reconstruct \"$1\" -o \"$2\" --delta 0.01; echo \"exit status $?\""
                   ${CLI} ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/forest_sample)
  set_tests_properties(cli.forest_certificate_sample PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "forest \\(delta 0.01\\): FAIL; 10 objects, [0-9]+ neighbouring pairs, 3 intersecting.*exit status 1")
endif()

# 2-D curation (issue 4): real series with hundreds of overlapping traces end with every pair of
# objects at least delta apart on every section (curate exits 1 otherwise), written back as a
# RECONSTRUCT series that reads again.
if(SYSTEM_SH)
  foreach(entry IN ITEMS
      "excel|reconstruct/pyrecon_test_series/excelTool/excel.ser"
      "calibration|reconstruct/pyrecon_test_series/calibrationTool/calibration.ser"
      "mito9|reconstruct/mesh_tools_misc/Mito9_series/mito9.ser"
      "jser_class|pyreconstruct_jser/class_series.jser")
    string(REPLACE "|" ";" parts "${entry}")
    list(POP_FRONT parts label path)
    add_test(NAME cli.curate_real.${label}
             COMMAND ${SYSTEM_SH} -c "test -e '${DATA}/${path}' || { echo 'shared data absent: skipped'; exit 77; }; rm -rf '${CMAKE_CURRENT_BINARY_DIR}/curated_${label}' && '${CLI}' -q curate '${DATA}/${path}' --delta 0.01 -o '${CMAKE_CURRENT_BINARY_DIR}/curated_${label}/out.ser' && '${CLI}' -q info '${CMAKE_CURRENT_BINARY_DIR}/curated_${label}/out.ser' > /dev/null && echo curated-and-reread")
    set_tests_properties(cli.curate_real.${label} PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                         PASS_REGULAR_EXPRESSION "after: 0 pairs closer than delta.*curated-and-reread")
  endforeach()
endif()

# The app's curation is the CLI's: same summary on a phantom with deliberate overlaps.
if(TARGET ultramesh AND XVFB_RUN AND SYSTEM_SH)
  add_test(NAME gui.curate_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_curate.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${CMAKE_CURRENT_BINARY_DIR}/gui_curate)
  set_tests_properties(gui.curate_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 180
                       PASS_REGULAR_EXPRESSION "curation matches")
  add_test(NAME gui.export_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_export.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_export)
  set_tests_properties(gui.export_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 180
                       PASS_REGULAR_EXPRESSION "export matches")
  add_test(NAME gui.cable_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_cable.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_cable)
  set_tests_properties(gui.cable_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "cable models match")
  add_test(NAME gui.forest_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_forest.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_forest)
  set_tests_properties(gui.forest_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 180
                       PASS_REGULAR_EXPRESSION "forest matches")
  add_test(NAME gui.improve_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_improve.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_improve)
  set_tests_properties(gui.improve_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "improvement matches")
  add_test(NAME gui.failure_exits
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_failure_exits.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh>
                   ${CMAKE_CURRENT_BINARY_DIR}/gui_failure)
  set_tests_properties(gui.failure_exits PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 180 PASS_REGULAR_EXPRESSION "failures exit")
  add_test(NAME gui.remesh_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_remesh.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_remesh)
  set_tests_properties(gui.remesh_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400 PASS_REGULAR_EXPRESSION "remesh matches")
  add_test(NAME gui.gvd_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_gvd.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_gvd)
  set_tests_properties(gui.gvd_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400 PASS_REGULAR_EXPRESSION "gvd in the app matches")
  add_test(NAME gui.section_images_real
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_images.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh>
                   ${ULTRAMESH_SHARED_DATA}/reconstruct/synapseweb_small/Reconstruct-experiments/Transforms/Cube_Ideal.ser
                   ${CMAKE_CURRENT_BINARY_DIR}/gui_images)
  set_tests_properties(gui.section_images_real PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "section images drawn|SKIP")
  add_test(NAME gui.patch_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_patch.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_patch)
  set_tests_properties(gui.patch_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "patch and trace in the app match")
  add_test(NAME gui.view3d_baseline
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_view3d_baseline.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh>
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser
                   ${PROJECT_SOURCE_DIR}/tests/data/baselines/phantom_surfaces_view3d.png ${CMAKE_CURRENT_BINARY_DIR}/gui_view3d)
  set_tests_properties(gui.view3d_baseline PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "3-D view matches its baseline")
  add_test(NAME gui.project_round_trip
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_project.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh>
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_project)
  set_tests_properties(gui.project_round_trip PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400
                       PASS_REGULAR_EXPRESSION "project saved, reopened and recovered")
  add_test(NAME gui.aligned_cells_match_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_aligned.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_aligned)
  set_tests_properties(gui.aligned_cells_match_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400
                       PASS_REGULAR_EXPRESSION "aligned cells in the app match")
  add_test(NAME gui.volume_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_volume.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_volume)
  set_tests_properties(gui.volume_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400 PASS_REGULAR_EXPRESSION "volume in the app matches")
  add_test(NAME gui.mesh_file_remesh
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_mesh_open.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_mesh_open)
  set_tests_properties(gui.mesh_file_remesh PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 500 PASS_REGULAR_EXPRESSION "mesh files open")
  add_test(NAME gui.simulation_matches_cli
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gui_simulation.sh ${XVFB_RUN} $<TARGET_FILE:ultramesh> ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gui_simulation
                   1,1,1,2,2,2)
  set_tests_properties(gui.simulation_matches_cli PROPERTIES LABELS gui RESOURCE_LOCK xvfb TIMEOUT 400 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "app = CLI|skipped")
endif()

# z-only separation on a real window of excel (103 objects, 31 sections).
if(SYSTEM_SH)
  add_test(NAME cli.separate_real_window
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/separate_window.sh ${CLI}
                   ${DATA}/reconstruct/pyrecon_test_series/excelTool/excel.ser ${CMAKE_CURRENT_BINARY_DIR}/separate_window)
  set_tests_properties(cli.separate_real_window PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "separation works")
endif()

# MCell MDL export: the model holds every object, instantiated, with contact regions on both
# sides, and reads back as the same forest (same certificate) as the meshes it was written from.
if(SYSTEM_SH)
  add_test(NAME cli.mdl_export_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/mdl_export.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/mdl_sample)
  set_tests_properties(cli.mdl_export_sample PROPERTIES LABELS cli PASS_REGULAR_EXPRESSION "MCell model checked")
  add_test(NAME cli.mdl_export_real_window
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/mdl_export.sh ${CLI}
                   ${DATA}/reconstruct/pyrecon_test_series/excelTool/excel.ser ${CMAKE_CURRENT_BINARY_DIR}/mdl_window
                   --window 8,4,10,6 --sections 50:80 --curate --separate)
  set_tests_properties(cli.mdl_export_real_window PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "MCell model checked")
endif()

# Issue 4's "done when" on the two big real series: every object, all together, curated, tiled,
# separated and certified: each object closed, manifold, outward, through its contours, and the
# forest free of intersections with every pair at least delta apart (exit 0 only then).
if(SYSTEM_SH)
  foreach(series calibrationTool/calibration excelTool/excel)
    get_filename_component(label ${series} NAME)
    set(path ${DATA}/reconstruct/pyrecon_test_series/${series}.ser)
    if(EXISTS ${path})
      add_test(NAME cli.forest_real.${label}
               COMMAND ${SYSTEM_SH} -c "\"$0\" -q reconstruct \"$1\" -o \"$2\" --curate --separate --delta 0.01 --single-file; echo \"exit status $?\""
                       ${CLI} ${path} ${CMAKE_CURRENT_BINARY_DIR}/forest_${label})
      set_tests_properties(cli.forest_real.${label} PROPERTIES LABELS cli TIMEOUT 900
        PASS_REGULAR_EXPRESSION " 0 failed;.*forest \\(delta 0.01\\): PASS.*exit status 0")
    endif()
  endforeach()
endif()

# The label volumes as forests: every label touches its neighbours along whole boundaries. The
# pinky40 window holds the labels whose curated contours the tiler could not use before the
# curation grid was made global (label_43, label_405, label_1065: "a constraint was split during
# triangulation"; label_135 self-intersecting); gala train is the whole volume (11 of its 87
# labels failed on a grid of 10^6 units to delta).
if(SYSTEM_SH)
  foreach(case
      "pinky40_window|labels/pinky40_cutout/connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.nhdr|--window 5.5,7.9,6.0,8.2|13"
      "gala_train|labels/gala_fibsem/train-gt.gzip.h5||87")
    string(REPLACE "|" ";" case "${case}")
    list(GET case 0 label)
    list(GET case 1 file)
    list(GET case 2 extra)
    list(GET case 3 objects)
    if(EXISTS ${DATA}/${file})
      add_test(NAME cli.forest_real.${label}
               COMMAND ${SYSTEM_SH} -c "\"$0\" -q reconstruct \"$1\" -o \"$2\" --curate --separate --delta 0.01 --single-file ${extra}; echo \"exit status $?\""
                       ${CLI} ${DATA}/${file} ${CMAKE_CURRENT_BINARY_DIR}/forest_${label})
      set_tests_properties(cli.forest_real.${label} PROPERTIES LABELS cli TIMEOUT 900
        PASS_REGULAR_EXPRESSION "${objects} objects: ${objects} ok, 0 failed;.*forest \\(delta 0.01\\): PASS.*exit status 0")
    endif()
  endforeach()
endif()

# Cable models (issue 6): the healed neuropil axon of the shared meshes and every dendrite of the
# calibration series (reconstructed first) reduced to cables, each loaded, measured and simulated
# in NEURON; an open mesh is refused with its object named.
if(SYSTEM_SH)
  add_test(NAME cli.cable_neuron.kinney_axon
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/cable_neuron.sh ${CLI}
                   ${DATA}/meshes/neuropil_kinney/meshheal/a001_healed.mesh ${CMAKE_CURRENT_BINARY_DIR}/cable_kinney)
  set_tests_properties(cli.cable_neuron.kinney_axon PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "every cable model loads and simulates in NEURON")
  add_test(NAME cli.cable_neuron.calibration_dendrites
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/cable_neuron.sh ${CLI}
                   ${DATA}/reconstruct/pyrecon_test_series/calibrationTool/calibration.ser
                   ${CMAKE_CURRENT_BINARY_DIR}/cable_calibration --objects "^d[0-9]+( copy|_copy)?$")
  set_tests_properties(cli.cable_neuron.calibration_dendrites PROPERTIES LABELS cli TIMEOUT 600 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "every cable model loads and simulates in NEURON")
  add_test(NAME cli.cable_neuron.sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/cable_neuron.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/cable_sample)
  set_tests_properties(cli.cable_neuron.sample PROPERTIES LABELS cli TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "every cable model loads and simulates in NEURON")
  # Every shared watertight mesh (elk, fish and the others of chapters 3-4; handles up to genus
  # 3, several components): not neurons, but each must still become a NEURON model.
  foreach(name IN ITEMS camel elk fish gargoyle genus3 high_genus octopus rocker-arm)
    add_test(NAME cli.cable_neuron.watertight_${name}
             COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/cable_neuron.sh ${CLI}
                     ${DATA}/meshes/watertight/${name}.off ${CMAKE_CURRENT_BINARY_DIR}/cable_watertight_${name})
    set_tests_properties(cli.cable_neuron.watertight_${name} PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77
                         PASS_REGULAR_EXPRESSION "every cable model loads and simulates in NEURON")
  endforeach()
  if(EXISTS ${DATA}/meshes/neuropil_kinney/meshheal/a001.mesh)
    add_test(NAME cli.cable_open_mesh_refused
             COMMAND ${SYSTEM_SH} -c "\"$0\" -q cable \"$1\" -o \"$2\"; echo \"exit status $?\""
                     ${CLI} ${DATA}/meshes/neuropil_kinney/meshheal/a001.mesh ${CMAKE_CURRENT_BINARY_DIR}/cable_open)
    set_tests_properties(cli.cable_open_mesh_refused PROPERTIES LABELS cli
      PASS_REGULAR_EXPRESSION "object 'a001': not reduced: edge [0-9]+-[0-9]+ is a boundary edge.*verify.*exit status 1")
  endif()
endif()

# repair: the broken Kinney neuropil meshes (soups, cracks, bow-ties, self-intersections) fail
# verify before and pass after; repairing the result again changes nothing.
if(SYSTEM_SH)
  set(KINNEY ${DATA}/meshes/neuropil_kinney)
  add_test(NAME cli.repair_kinney_meshes
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/repair_and_verify.sh ${CLI} ${CMAKE_CURRENT_BINARY_DIR}/repair_out
                   ${KINNEY}/meshheal/a001.mesh ${KINNEY}/meshheal/a003.mesh ${KINNEY}/meshheal/a004.mesh
                   ${KINNEY}/meshheal/a006.mesh ${KINNEY}/meshheal/a023.mesh ${KINNEY}/meshheal/d000.mesh
                   ${KINNEY}/meshfuse/g.mesh ${KINNEY}/meshheal/a001_healed.mesh)
  set_tests_properties(cli.repair_kinney_meshes PROPERTIES LABELS cli SKIP_RETURN_CODE 77)
  add_test(NAME cli.quality_table COMMAND ${CLI} -q quality ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser --objects "^(d01|a01)$")
  set_tests_properties(cli.quality_table PROPERTIES LABELS cli
    PASS_REGULAR_EXPRESSION "object +triangles +min-ang.*\nd01 +[0-9]+ +[0-9.]+ .*\na01 ")
endif()

# improve: the bundled phantom as a forest, decimated and improved with delta kept, certified by
# improve and again by verify from the written file.
if(SYSTEM_SH)
  add_test(NAME cli.improve_forest_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/improve_and_verify.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/improve_out 0.01)
  set_tests_properties(cli.improve_forest_sample PROPERTIES LABELS cli SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# Remeshing (issue 8) on the phantom's dendrite.
if(SYSTEM_SH)
  add_test(NAME cli.remesh_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/remesh_and_verify.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/remesh_out)
  set_tests_properties(cli.remesh_sample PROPERTIES LABELS cli TIMEOUT 300 PASS_REGULAR_EXPRESSION "remesh passed")
endif()

# The GVD of issue 9 on the bundled phantom's forest: gvd, path, explode.
if(SYSTEM_SH)
  add_test(NAME cli.gvd_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/gvd_cli.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/gvd_out)
  set_tests_properties(cli.gvd_sample PROPERTIES LABELS cli TIMEOUT 300 PASS_REGULAR_EXPRESSION "gvd passed")
  # Aligned cells (issue 9, deliverable 6) with TetGen's count for the same box; VTK reads the .vtu.
  if(SYSTEM_PYTHON)
    add_test(NAME cli.aligned_cells_sample
             COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/aligned_cells.sh ${CLI} ${SYSTEM_PYTHON}
                     ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/aligned_out)
    set_tests_properties(cli.aligned_cells_sample PROPERTIES LABELS cli TIMEOUT 400 PASS_REGULAR_EXPRESSION "aligned cells passed")
  endif()
  # Volumes (issue 10): sdf -> HDF5 (h5ls, h5dump, h5py) -> isosurface, spectrum, contour tree.
  add_test(NAME cli.volume_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/volume_cli.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/volume_out)
  set_tests_properties(cli.volume_sample PROPERTIES LABELS cli TIMEOUT 300 PASS_REGULAR_EXPRESSION "volume cli passed")
endif()

# The simulation chain of issue 7 on the bundled phantom: forest -> improve -> ECS -> tetgen.
if(SYSTEM_SH)
  add_test(NAME cli.simulation_chain_sample
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/simulation_chain.sh ${CLI}
                   ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/chain_out
                   1,1,1,2,2,2)
  set_tests_properties(cli.simulation_chain_sample PROPERTIES LABELS cli SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# Reconstruction in blocks (issue 11): one go, killed and resumed, two batches, one thread and
# three MPI ranks give the same meshes and certificate, and the triangles of the whole-series run.
add_test(NAME cli.blocks_resume_mpi
         COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/blocks.sh ${CLI}
                 ${PROJECT_SOURCE_DIR}/sample_data/phantom/phantom.ser ${CMAKE_CURRENT_BINARY_DIR}/blocks)
set_tests_properties(cli.blocks_resume_mpi PROPERTIES LABELS cli TIMEOUT 600 PASS_REGULAR_EXPRESSION "blocks agree")
# Peak memory in blocks does not grow with the length of the objects (phantom 50 vs 400 sections).
add_test(NAME cli.blocks_memory_flat
         COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/blocks_memory.sh ${CLI} ${CMAKE_CURRENT_BINARY_DIR}/blocks_memory)
set_tests_properties(cli.blocks_memory_flat PROPERTIES LABELS cli TIMEOUT 600 PASS_REGULAR_EXPRESSION "memory flat in blocks")
# The same on the whole excel series: certified, the whole run's triangles, under half its peak
# memory, and two MPI ranks byte for byte the single process.
set(excel_series ${DATA}/reconstruct/pyrecon_test_series/excelTool/excel.ser)
if(SYSTEM_SH AND EXISTS ${excel_series})
  add_test(NAME cli.blocks_real.excel
           COMMAND ${SYSTEM_SH} ${CMAKE_CURRENT_SOURCE_DIR}/blocks_real.sh ${CLI} ${excel_series}
                   ${CMAKE_CURRENT_BINARY_DIR}/blocks_excel)
  set_tests_properties(cli.blocks_real.excel PROPERTIES LABELS cli TIMEOUT 900
                       PASS_REGULAR_EXPRESSION "real series in blocks agrees")
endif()

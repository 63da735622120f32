# The main job: study case 2 with the four snapshots of its evolution figure and a movie.
base: paper/case2.yaml
scene:
  name: case2
  description: "Study case 2 with snapshots at 2 t c_r / L = 0.11, 0.26, 0.67, 1.2 and a 720p movie"
output:
  snapshot_times: [0.11, 0.26, 0.67, 1.2]
render:
  width: 1280
  height: 720
  field: sigma_max
  mp4: true

"""Every reference number of the thesis ([D0]) that the pipeline reports ours next to, in one place.

Simulation experiment (§8.3, Tables 8.2–8.4): per world setting 1–4 and algorithm, the mean
number of regions per decomposition and of poses per region, and the mean number of features
visible per pose. The lab dataset (§8.3.2, the 6 m x 3 m area; SPEC §5.5): the regions of B.2,
the classes before and after filtering and their visibility areas.
"""

ALGORITHMS = ("A.1", "A.2", "A.3", "B.1", "B.2", "C")  # the thesis's six greedy algorithms

SIM_REGIONS = {  # Table 8.2: mean number of regions per decomposition
    1: {"A.1": 173.81, "A.2": 156.96, "A.3": 154.97, "B.1": 127.76, "B.2": 112.63, "C": 140.10},
    2: {"A.1": 59.30, "A.2": 56.45, "A.3": 54.72, "B.1": 44.74, "B.2": 42.10, "C": 44.17},
    3: {"A.1": 112.40, "A.2": 100.46, "A.3": 98.97, "B.1": 82.11, "B.2": 73.08, "C": 82.29},
    4: {"A.1": 44.71, "A.2": 40.00, "A.3": 39.11, "B.1": 31.99, "B.2": 30.02, "C": 31.11},
}
SIM_POSES = {  # Table 8.3: mean number of poses per region
    1: {"A.1": 70.76, "A.2": 76.49, "A.3": 75.74, "B.1": 80.60, "B.2": 80.99, "C": 71.85},
    2: {"A.1": 253.88, "A.2": 276.37, "A.3": 272.83, "B.1": 281.63, "B.2": 279.81, "C": 251.86},
    3: {"A.1": 69.04, "A.2": 74.60, "A.3": 73.95, "B.1": 78.63, "B.2": 79.29, "C": 71.61},
    4: {"A.1": 215.15, "A.2": 237.68, "A.3": 234.67, "B.1": 244.44, "B.2": 241.26, "C": 218.56},
}
SIM_FEATURES_PER_POSE = {1: 30, 2: 95, 3: 41, 4: 117}  # Table 8.4

LAB_REGIONS = {("B.2", 4, 0): 7, ("B.2", 4, 1): 9}  # §8.3.2: regions of (algorithm, k, eps) on the lab
LAB_FILTERING = {  # §6.2.2 / §8.3.2: classes before and after filtering, visibility area (poses)
    "classes_before": 897, "classes_after": 554, "region_poses_mean": 33, "region_poses_median": 23,
}
LAB_POSES = 300  # §8.3.2: the lab's 25 x 12 pose grid, on which the pose counts below were set
MIN_POSES = 16  # the thesis counts classes seen from at least 16 poses (897 on its data)

import sys

from tests.corpus.makers import one_grasp_set

one_grasp_set(sys.argv[2])

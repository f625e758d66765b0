"""nbgrader configuration of the SPI course (docs/assignments.md). Run nbgrader from this folder:

    cd course
    nbgrader generate_assignment a1_step_cycle_reward   # source/ -> release/ (student version)
    nbgrader autograde a1_step_cycle_reward             # submitted/ -> autograded/

`source/` is kept in git; `release/`, `submitted/`, `autograded/`, `feedback/` and the
gradebook are made by nbgrader (course/.gitignore).
"""

c = get_config()  # noqa: F821 - nbgrader provides it when it loads this file

c.CourseDirectory.course_id = "multiped-spi"

# what a student finds in place of a solution
c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE\nraise NotImplementedError()"}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"

# autograding runs every notebook once; the capstone's learner runs take under a minute
c.Execute.timeout = 600

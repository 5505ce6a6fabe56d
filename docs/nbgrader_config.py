# nbgrader's configuration for a course run from the workbook (docs/instructor.md, "Grading
# with nbgrader"): copy it into the course folder as nbgrader_config.py. tests/test_classroom.py
# builds a course with this very file.
c = get_config()  # noqa: F821 (nbgrader's config loader provides it)

c.CourseDirectory.course_id = "vbi-workbook"
# the student edition's stub (vbi.teach.classroom.CODE_STUB): check() then says "not answered
# yet", and Run All goes on to the end of the notebook
c.ClearSolutions.code_stub = {
    "python": "answer = None  # YOUR ANSWER HERE: replace None by your number (or its code)"}
# the longest notebook (11, the Monte Carlo study) runs for minutes on a laptop
c.Execute.timeout = 1800

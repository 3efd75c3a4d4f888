; expect: 5:21 negative facts are not allowed in `:init`
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a) (not (clear b)))
  (:goal (on a b)))
